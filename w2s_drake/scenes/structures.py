"""Sites and structures of the environment types: walls, open boxes, shelves, cubbies.

A site is where the payload (the target to grasp, or the container to place into)
goes. Its frame S has its origin on the payload's support surface, z up, and +x
pointing away from the robot (into a shelf or cubby, whose open side faces -x). A
structure is a list of fixed Box parts built in S with random dimensions; regions in S
say where the payload and clutter may stand, and an approach cone says from where the
gripper may come. DESIGN §4 lists the types:

1. open table, sparse clutter          4. open-top box, random wall heights
2. dense clutter close to the target   5. shelf: a board with a board above it
3. one or two tall panels beside it    6. cubby: a cabinet open on one side only
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RollPitchYaw

from w2s_drake.scenes import spec as sp

STRUCTURE_RGBA = [0.82, 0.78, 0.7, 1.0]
# Thickness of boards and panels, m.
BOARD = 0.02
# Room above the payload under a shelf's upper board or a cubby's top, m. The hand
# reaches 7 cm above a horizontal grasp (its wrist camera; more on a tilted one) and
# the grasp skill lifts it 10 cm after closing: with the former 10-20 cm (shelf
# 12-20) the oracle found no way in and out for most low targets (docs/scenes.md).
HEADROOM = (0.17, 0.25)
# A cubby is 14-26 cm wider inside than the payload or the hand (HAND_SPAN across
# the fingers), whichever is wider, and the payload's centre at least
# HAND_HALF_SPAN from its sides: swept back from a grasp whose approach is 20
# degrees off the cubby's axis the hand spans 15 cm to either side (the payload's
# yaw, and so its grasps', is random).
HAND_SPAN = 0.2
HAND_HALF_SPAN = 0.15


@dc.dataclass(frozen=True)
class Region:
    """An axis-aligned rectangle in S at height z (a support surface), m."""

    x: tuple[float, float]
    y: tuple[float, float]
    z: float = 0.0
    # The structure part the region lies on ("table" for the table top).
    support: str = "table"
    # Whether an object's whole footprint must lie inside (else only its origin).
    contain: bool = True

    def sample(self, rng: np.random.Generator, margin: float) -> np.ndarray | None:
        """A point p_S ``margin`` or more inside the rectangle; None if too narrow."""
        (x0, x1), (y0, y1) = self.x, self.y
        margin = margin if self.contain else 0.0
        if x1 - x0 < 2 * margin or y1 - y0 < 2 * margin:
            return None
        return np.array(
            [
                rng.uniform(x0 + margin, x1 - margin),
                rng.uniform(y0 + margin, y1 - margin),
            ]
            + [self.z]
        )


@dc.dataclass
class Site:
    """A site, its structure and where things go (see the module docstring)."""

    # Pose of the site frame in the world.
    X_WS: RigidTransform
    # Fixed structure parts, world poses.
    parts: list[sp.SceneObject]
    # Where the payload may stand, in S.
    payload_region: Region
    # Where clutter may stand, in S; sampled with the given weights.
    clutter_regions: list[Region]
    clutter_weights: list[float]
    # The gripper's approach direction (hand +z) must lie within approach_cone (rad)
    # of approach_W (unit, world).
    approach_W: np.ndarray
    approach_cone: float


def build_site(
    env_type: int,
    rng: np.random.Generator,
    *,
    payload_radius: float,
    payload_height: float,
    task: str = "grasp",
) -> Site:
    """Samples a site of ``env_type`` around a payload of the given footprint.

    Args:
        env_type: 1-6 (DESIGN §4).
        rng: The random source.
        payload_radius: Horizontal radius of the payload's footprint, m.
        payload_height: Height of the payload, m.
        task: "grasp" or "place"; placing needs headroom for the held object above
            the container.
    """
    builders = {1: _open, 2: _open, 3: _walls, 4: _box, 5: _shelf, 6: _cubby}
    if env_type not in builders:
        raise sp.SceneSpecError(f"env_type: {env_type!r} is not one of {sp.ENV_TYPES}")
    # The site lies in the reachable band in front of the robot.
    distance = rng.uniform(0.48, 0.62) if env_type >= 5 else rng.uniform(0.42, 0.62)
    azimuth = rng.uniform(-0.7, 0.7)
    if env_type in (5, 6):
        # Shelves and cubbies open roughly towards the robot.
        yaw = azimuth + rng.uniform(-0.5, 0.5)
    else:
        yaw = rng.uniform(-np.pi, np.pi)
    p_WS = [distance * np.cos(azimuth), distance * np.sin(azimuth), 0.0]
    X_WS = RigidTransform(RollPitchYaw(0, 0, yaw), p_WS)
    # Room above the payload: the gripper (and for placing, the held object).
    extra = 0.12 if task == "place" else 0.0
    return builders[env_type](
        rng, X_WS, r=payload_radius, h=payload_height + extra, dense=env_type == 2
    )


def _part(name: str, size, p_SP, X_WS: RigidTransform) -> sp.SceneObject:
    """A fixed box part of the given size centred at p_SP (in S)."""
    X_WP = X_WS @ RigidTransform(np.asarray(p_SP, dtype=float))
    return sp.SceneObject(
        name=name,
        shape=sp.Box(size=[float(s) for s in size]),
        X_WO=Transform(X_WP),
        fixed=True,
        mass=1.0,
        rgba=list(STRUCTURE_RGBA),
    )


def _around(half: float, *, contain: bool = True) -> Region:
    return Region(x=(-half, half), y=(-half, half), contain=contain)


_DOWN = np.array([0.0, 0.0, -1.0])


def _open(rng, X_WS, *, r, h, dense):
    half = 0.17 if dense else 0.3
    return Site(
        X_WS=X_WS,
        parts=[],
        payload_region=_around(0.01, contain=False),
        clutter_regions=[_around(half + r)],
        clutter_weights=[1.0],
        approach_W=_DOWN,
        approach_cone=np.deg2rad(90),
    )


def _walls(rng, X_WS, *, r, h, dense):
    parts = []
    length, height = rng.uniform(0.3, 0.55), rng.uniform(0.25, 0.45)
    gap = r + rng.uniform(0.05, 0.1)
    x = rng.uniform(-0.1, 0.1)
    parts.append(
        _part("wall_0", [length, BOARD, height], [x, gap + BOARD / 2, height / 2], X_WS)
    )
    if rng.random() < 0.5:
        length2, height2 = rng.uniform(0.25, 0.5), rng.uniform(0.25, 0.45)
        gap2 = r + rng.uniform(0.05, 0.12)
        if rng.random() < 0.5:  # a corridor: a second panel on the other side
            p = [rng.uniform(-0.1, 0.1), -gap2 - BOARD / 2, height2 / 2]
            parts.append(_part("wall_1", [length2, BOARD, height2], p, X_WS))
        else:  # a corner: a panel behind the target
            p = [gap2 + BOARD / 2, gap - length2 / 2 + BOARD, height2 / 2]
            parts.append(_part("wall_1", [BOARD, length2, height2], p, X_WS))
    return Site(
        X_WS=X_WS,
        parts=parts,
        payload_region=_around(0.01, contain=False),
        clutter_regions=[_around(0.28 + r)],
        clutter_weights=[1.0],
        approach_W=_DOWN,
        approach_cone=np.deg2rad(80),
    )


def _box(rng, X_WS, *, r, h, dense):
    a, b = r + rng.uniform(0.05, 0.12), r + rng.uniform(0.05, 0.12)
    heights = rng.uniform(0.06, 0.2, size=4)
    t = 0.015
    parts = [
        _part(
            "box_wall_0",
            [t, 2 * b + 2 * t, heights[0]],
            [a + t / 2, 0, heights[0] / 2],
            X_WS,
        ),
        _part(
            "box_wall_1",
            [t, 2 * b + 2 * t, heights[1]],
            [-a - t / 2, 0, heights[1] / 2],
            X_WS,
        ),
        _part(
            "box_wall_2", [2 * a, t, heights[2]], [0, b + t / 2, heights[2] / 2], X_WS
        ),
        _part(
            "box_wall_3", [2 * a, t, heights[3]], [0, -b - t / 2, heights[3] / 2], X_WS
        ),
    ]
    inside = Region(x=(-a, a), y=(-b, b))
    return Site(
        X_WS=X_WS,
        parts=parts,
        payload_region=Region(
            x=(-a + r + 0.02, a - r - 0.02), y=(-0.02, 0.02), contain=False
        ),
        clutter_regions=[inside, _around(max(a, b) + 0.2)],
        clutter_weights=[0.5, 0.5],
        approach_W=_DOWN,
        approach_cone=np.deg2rad(50),
    )


def _shelf(rng, X_WS, *, r, h, dense):
    z = rng.uniform(0.04, 0.2)  # top of the lower board
    depth, width = 2 * r + rng.uniform(0.12, 0.2), rng.uniform(0.4, 0.65)
    headroom = h + rng.uniform(*HEADROOM)
    top = z + headroom  # underside of the upper board
    parts = [
        _part("shelf_board", [depth, width, BOARD], [0, 0, z - BOARD / 2], X_WS),
        _part("shelf_top", [depth, width, BOARD], [0, 0, top + BOARD / 2], X_WS),
        _part(
            "shelf_side_0",
            [depth, BOARD, top + BOARD],
            [0, width / 2 + BOARD / 2, (top + BOARD) / 2],
            X_WS,
        ),
        _part(
            "shelf_side_1",
            [depth, BOARD, top + BOARD],
            [0, -width / 2 - BOARD / 2, (top + BOARD) / 2],
            X_WS,
        ),
    ]
    if rng.random() < 0.5:
        p = [depth / 2 + BOARD / 2, 0, (top + BOARD) / 2]
        parts.append(
            _part("shelf_back", [BOARD, width + 2 * BOARD, top + BOARD], p, X_WS)
        )
    on_board = Region(
        x=(-depth / 2, depth / 2), y=(-width / 2, width / 2), z=z, support="shelf_board"
    )
    payload = Region(
        x=(-depth / 2 + r + 0.01, depth / 2 - r - 0.02),
        y=(-width / 4, width / 4),
        z=z,
        support="shelf_board",
        contain=False,
    )
    return Site(
        X_WS=X_WS,
        parts=parts,
        payload_region=payload,
        clutter_regions=[on_board, _around(0.1 + width / 2)],
        clutter_weights=[0.7, 0.3],
        approach_W=X_WS.rotation().col(0),
        approach_cone=np.deg2rad(50),
    )


def _cubby(rng, X_WS, *, r, h, dense):
    z = rng.uniform(0.0, 0.15)  # top of the bottom board (0: the table itself)
    # As wide as the payload or the hand, whichever is wider, and some.
    width = max(2 * r, HAND_SPAN) + rng.uniform(0.14, 0.26)
    depth = 2 * r + rng.uniform(0.1, 0.18)
    height = h + rng.uniform(*HEADROOM)
    top = z + height
    support = "table"
    parts = [
        _part(
            "cubby_top",
            [depth + BOARD, width + 2 * BOARD, BOARD],
            [BOARD / 2, 0, top + BOARD / 2],
            X_WS,
        ),
        _part(
            "cubby_back",
            [BOARD, width + 2 * BOARD, top],
            [depth / 2 + BOARD / 2, 0, top / 2],
            X_WS,
        ),
        _part(
            "cubby_side_0",
            [depth, BOARD, top],
            [0, width / 2 + BOARD / 2, top / 2],
            X_WS,
        ),
        _part(
            "cubby_side_1",
            [depth, BOARD, top],
            [0, -width / 2 - BOARD / 2, top / 2],
            X_WS,
        ),
    ]
    if z > 0.0:
        parts.append(_part("cubby_bottom", [depth, width, z], [0, 0, z / 2], X_WS))
        support = "cubby_bottom"
    inside = Region(
        x=(-depth / 2, depth / 2), y=(-width / 2, width / 2), z=z, support=support
    )
    # The payload's centre leaves room for the hand on both sides of it.
    side = max(width / 2 - HAND_HALF_SPAN, 0.0)
    payload = Region(
        x=(-depth / 2 + r + 0.02, depth / 2 - r - 0.01),
        y=(max(-width / 2 + r + 0.02, -side), min(width / 2 - r - 0.02, side)),
        z=z,
        support=support,
        contain=False,
    )
    return Site(
        X_WS=X_WS,
        parts=parts,
        payload_region=payload,
        clutter_regions=[inside, _around(0.12 + width / 2)],
        clutter_weights=[0.5, 0.5],
        approach_W=X_WS.rotation().col(0),
        approach_cone=np.deg2rad(45),
    )
