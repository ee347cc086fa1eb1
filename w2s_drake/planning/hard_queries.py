"""Hard reaching queries: deep shelves, open boxes, cages, reaches under a table.

Harder than the env-type sets of reaching_queries.py: thin (1 cm) boards and bars,
narrow openings, and goals close to objects (the TCP 3-6 cm from the target's
centre, where its fingers are a few millimetres to a couple of centimetres from it
and from the structure). Four families, each a primitive-only scene with a 5 cm
square box as the target:

- ``deep_shelf``: a shelf 35-42 cm deep with side walls and a back, 8-12 cm of
  headroom over an 18 cm target,
  the target near the back; the hand goes in horizontally;
- ``box``: an open box 16-22 cm wide with walls 15-25 cm high, clutter inside; the
  hand comes down into it;
- ``cage``: four posts with rings of bars at mid height and at the top, the target
  on the floor inside; the hand comes down through the top ring;
- ``under_table``: a raised board on two legs, the target on the table under it;
  the hand reaches in horizontally under the board.

Everything is drawn from one numpy Generator, so a seed fixes the whole set.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from w2s_drake.planning.collision_checker import PandaCollisionChecker
from w2s_drake.planning.reaching_queries import (
    ReachingQuery,
    SolvePregraspIk,
    _board,
    _clutter,
    _pose,
)
from w2s_drake.robot.panda import Q_HOME
from w2s_drake.scenes.spec import Box, SceneObject, SceneSpec

HARD_FAMILIES = ("deep_shelf", "box", "cage", "under_table")
# Board and bar thickness, m.
THIN = 0.01
# TCP distance back from the target's centre along the approach, m.
BACK = (0.03, 0.06)
# The env type each family is filed under (SceneSpec.env_type).
_ENV_TYPE = {"deep_shelf": 6, "box": 4, "cage": 4, "under_table": 5}


def _frame(rng: np.random.Generator, r_range, phi_range=(-0.4, 0.4)) -> RigidTransform:
    """A structure frame S on the table facing the robot (x away from it), +-15 deg."""
    r, phi = rng.uniform(*r_range), rng.uniform(*phi_range)
    yaw = phi + rng.uniform(-0.25, 0.25)
    return RigidTransform(
        RollPitchYaw(0, 0, yaw), [r * np.cos(phi), r * np.sin(phi), 0]
    )


def _target(
    X_WS: RigidTransform, p_S, z_base: float = 0.0, height: float = 0.1
) -> SceneObject:
    """A 5 x 5 cm box of ``height`` standing at p_S (structure frame) on z_base."""
    p_W = X_WS @ np.array([p_S[0], p_S[1], 0.0])
    yaw = RollPitchYaw(X_WS.rotation()).yaw_angle()
    return SceneObject(
        name="target",
        shape=Box(size=[0.05, 0.05, height]),
        X_WO=_pose([p_W[0], p_W[1], z_base + height / 2], yaw),
        mass=0.2,
        rgba=[0.2, 0.8, 0.2, 1.0],
    )


def MakeHardScene(
    family: str, rng: np.random.Generator
) -> tuple[SceneSpec, np.ndarray]:
    """A primitive-only scene of one hard family (module docstring).

    Returns:
        The scene, and the unit direction (world) the hand approaches the target in.
    """
    if family not in HARD_FAMILIES:
        raise ValueError(f"family: {family!r} is not one of {HARD_FAMILIES}")
    scene = SceneSpec(env_type=_ENV_TYPE[family], seed=int(rng.integers(2**31)))
    parts = []
    if family == "deep_shelf":
        X_WS = _frame(rng, (0.42, 0.52))
        depth, width = rng.uniform(0.35, 0.42), rng.uniform(0.3, 0.38)
        z_base = rng.uniform(0.08, 0.25)
        headroom = 0.18 + rng.uniform(0.08, 0.12)
        # The opening at x = 0 (towards the robot), the back at x = depth.
        h = headroom + 2 * THIN
        zc = z_base - THIN + h / 2
        parts += [
            ("shelf_board", [depth, width, THIN], [depth / 2, 0, z_base - THIN / 2]),
            ("shelf_top", [depth, width, THIN], [depth / 2, 0, z_base + headroom]),
            ("shelf_back", [THIN, width, h], [depth + THIN / 2, 0, zc]),
            ("shelf_left", [depth, THIN, h], [depth / 2, width / 2 + THIN / 2, zc]),
            ("shelf_right", [depth, THIN, h], [depth / 2, -width / 2 - THIN / 2, zc]),
            (
                "shelf_leg",
                [depth, THIN, z_base - THIN],
                [depth / 2, 0, (z_base - THIN) / 2],
            ),
        ]
        p_target = [depth - rng.uniform(0.1, 0.14), rng.uniform(-0.04, 0.04)]
        scene.target = _target(X_WS, p_target, z_base, height=0.18)
        approach = X_WS.rotation().matrix()[:, 0]
        clutter = (int(rng.integers(0, 3)), 0.1, z_base)
    elif family == "box":
        X_WS = _frame(rng, (0.45, 0.62))
        half = rng.uniform(0.08, 0.11)
        for k, (px, py, sx, sy) in enumerate(
            [
                (half, 0, THIN, 2 * half),
                (-half, 0, THIN, 2 * half),
                (0, half, 2 * half, THIN),
                (0, -half, 2 * half, THIN),
            ]
        ):
            wall_h = rng.uniform(0.15, 0.25)
            parts.append((f"box_wall_{k}", [sx, sy, wall_h], [px, py, wall_h / 2]))
        scene.target = _target(X_WS, rng.uniform(-0.02, 0.02, 2))
        approach = np.array([0.0, 0.0, -1.0])
        clutter = (int(rng.integers(1, 3)), half - 0.04, 0.0)
    elif family == "cage":
        X_WS = _frame(rng, (0.45, 0.6))
        half = rng.uniform(0.16, 0.19)
        height = rng.uniform(0.3, 0.38)
        bar = 0.015
        for i, (px, py) in enumerate([(1, 1), (1, -1), (-1, 1), (-1, -1)]):
            parts.append(
                (
                    f"cage_post_{i}",
                    [bar, bar, height],
                    [px * half, py * half, height / 2],
                )
            )
        for level, z in (("mid", rng.uniform(0.12, 0.18)), ("top", height)):
            for i, (px, py, sx, sy) in enumerate(
                [(half, 0, bar, 2 * half), (-half, 0, bar, 2 * half)]
                + [(0, half, 2 * half, bar), (0, -half, 2 * half, bar)]
            ):
                parts.append((f"cage_{level}_{i}", [sx, sy, bar], [px, py, z]))
        scene.target = _target(X_WS, rng.uniform(-0.03, 0.03, 2))
        approach = np.array([0.0, 0.0, -1.0])
        clutter = (int(rng.integers(0, 2)), half - 0.04, 0.0)
    else:  # under_table
        X_WS = _frame(rng, (0.45, 0.58))
        depth, width = rng.uniform(0.3, 0.4), rng.uniform(0.4, 0.6)
        z_top = rng.uniform(0.2, 0.28)
        parts += [
            ("shelf_top", [depth, width, 0.02], [depth / 2, 0, z_top + 0.01]),
            ("leg_left", [depth, THIN, z_top], [depth / 2, width / 2, z_top / 2]),
            ("leg_right", [depth, THIN, z_top], [depth / 2, -width / 2, z_top / 2]),
        ]
        p_target = [rng.uniform(0.1, 0.18), rng.uniform(-0.08, 0.08)]
        scene.target = _target(X_WS, p_target)
        approach = X_WS.rotation().matrix()[:, 0]
        clutter = (int(rng.integers(0, 3)), 0.12, 0.0)
    for name, size, p in parts:
        scene.structure.append(_board(name, size, p, X_WS))
    count, spread, z0 = clutter
    if count:
        _clutter(rng, scene, scene.target.X_WO.translation, count, spread, z0)
        scene.obstacles = [o for o in scene.obstacles if _inside_free(o, scene)]
    scene.validate()
    return scene, approach


def _inside_free(obj: SceneObject, scene: SceneSpec) -> bool:
    """Clutter clear of the target (8 cm) and of every structure part (2 cm)."""
    p = np.asarray(obj.X_WO.translation, dtype=float)
    if np.linalg.norm(p[:2] - np.asarray(scene.target.X_WO.translation)[:2]) < 0.08:
        return False
    for part in scene.structure:
        X_WB = part.X_WO.GetDeterministicValue()
        p_B = X_WB.inverse() @ p
        if np.all(np.abs(p_B) < np.asarray(part.shape.size) / 2 + 0.06):
            return False
    return True


def MakeHardQueries(
    *,
    families=HARD_FAMILIES,
    scenes_per_family: int,
    goals_per_scene: int,
    rng: np.random.Generator,
    make_checker,
) -> list[tuple[PandaCollisionChecker, list[ReachingQuery]]]:
    """Scenes with their checkers and queries; scenes without free goals are redrawn.

    Each goal is an IK pre-grasp (reaching_queries.SolvePregraspIk) along the
    family's approach, the TCP ``BACK`` from the target's centre, the hand within
    10 degrees of the approach; the start is Q_HOME.

    Args:
        make_checker: scene -> PandaCollisionChecker (the benchmark's settings).
    """
    out = []
    for family in families:
        made = 0
        for _ in range(10 * scenes_per_family):
            if made == scenes_per_family:
                break
            scene, approach = MakeHardScene(family, rng)
            checker = make_checker(scene)
            if not checker.check_config(Q_HOME):
                continue
            queries = []
            for _ in range(goals_per_scene):
                goal = SolvePregraspIk(
                    scene=scene,
                    checker=checker,
                    rng=rng,
                    approach=approach,
                    back=BACK,
                    max_tilt_deg=10.0,
                )
                if goal is not None:
                    queries.append(
                        ReachingQuery(scene, Q_HOME.copy(), goal[0], goal[1], family)
                    )
            if len(queries) == goals_per_scene:
                out.append((checker, queries))
                made += 1
    return out
