"""Grasp annotations: antipodal grasps sampled on an object's mesh (the role ACRONYM's
annotations played in the seed), filtered for the Panda hand, cached per object.

A grasp is the pose X_OG of the TCP frame G in the object frame O (G's y axis joins
the two contact points, its z axis is the approach direction) and the width between
the contacts. Sampling: surface points p1 with outward normals n1; a ray from p1 along
-n1 leaves the mesh at p2 with normal n2; the pair is antipodal when both normals lie
within the friction cone of the line p1-p2. Each pair gets several approach directions
around that line; a grasp is kept when the open hand, swept along its approach from
the pre-grasp, touches none of the object's surface samples. Physics re-validation in
the station (close, lift, shake) is done by grasp_validation.py.

Objects rest with O's z up on their lowest point. When fewer than ``MIN_USABLE`` of
the best grasps are usable there (approach not from below, fingertips clear of the
support: low and flat objects, whose best contacts are near the table), the object
is sampled again with ``USABLE_PASS_FACTOR`` times the candidates, keeping only usable
grasps before ranking. A user's object that still has no usable grasp (a thin-walled
cup: every ray leaves its wall a few mm in, narrower than the hand can pinch) is
sampled a third time with p2 the first exit along the ray that is far enough, across
the cavity (``across=True``: the fingers close on the outside of both walls); library
annotations never take this pass, so the library's grasps are those the shipped
demonstrations were recorded with. ``explain_no_grasp`` says why an object has none.
"""

import dataclasses as dc
import json
from pathlib import Path

import numpy as np
import trimesh

from w2s_drake.fileio import atomic_write_json
from w2s_drake.robot import panda

# Bump when sampling changes, so cached annotations are not reused.
ANNOTATION_VERSION = 1
# Fewer usable grasps than this among the best: sample again, usable ones only.
MIN_USABLE = 8
USABLE_PASS_FACTOR = 4
# Usable on a support: the approach rises at most this much (the scene check's
# MAX_APPROACH_RISE) and the lowest fingertip corner stays this high above it, m.
MAX_RISE_DEG = 10.0
TIP_CLEARANCE = 0.004

# The hand in the TCP frame G (boxes: centre, half extents), from the URDF: fingers
# (pads 0.018 thick, 0.02 wide, from z = -0.045 to +0.009 about the TCP) at a given
# opening, and the palm (z <= -0.045).
_FINGER_HALF = np.array([0.010, 0.009, 0.027])
_FINGER_Z = 0.0584 + 0.027 - 0.1034
_PALM_CENTER = np.array([0.0, 0.0, 0.03 - 0.1034])
_PALM_HALF = np.array([0.03, 0.10, 0.03])


@dc.dataclass(frozen=True)
class GraspSamplerConfig:
    """Antipodal sampling parameters."""

    candidates: int = 600
    # Half-angle of the friction cone, deg.
    friction_cone_deg: float = 15.0
    # Contact widths accepted, m (the Panda opens to 0.08).
    min_width: float = 0.005
    max_width: float = 0.072
    # Approach directions tried around each contact line.
    rolls: int = 8
    # Pre-grasp distance along -z_G swept by the open hand, m.
    pregrasp_distance: float = 0.08
    # Clearance kept between the open hand and the object, m.
    clearance: float = 0.003
    # Grasps kept per object at most (best antipodal quality first).
    max_grasps: int = 64


@dc.dataclass(frozen=True)
class Grasp:
    """One grasp of an object."""

    X_OG: tuple  # 4x4 as nested tuples (hashable, JSON-able)
    width: float
    # Cosine of the worse of the two normals' angles to the contact line.
    quality: float

    def pose(self) -> np.ndarray:
        return np.array(self.X_OG, dtype=float)


def _hand_boxes(width: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """(centre, half extents) of the fingers at opening ``width`` and the palm, in G."""
    y = width / 2 + _FINGER_HALF[1]
    return [
        (np.array([0.0, y, _FINGER_Z]), _FINGER_HALF),
        (np.array([0.0, -y, _FINGER_Z]), _FINGER_HALF),
        (_PALM_CENTER, _PALM_HALF),
    ]


def hand_hits_points(
    points_G: np.ndarray, width: float, sweep: float = 0.0, margin: float = 0.0
) -> bool:
    """True if any point lies in the hand at ``width``, swept by ``sweep`` along -z,
    its boxes grown by ``margin`` on every side."""
    for centre, half in _hand_boxes(width):
        lo = centre - half - margin - [0, 0, sweep]
        hi = centre + half + margin
        inside = np.all((points_G >= lo) & (points_G <= hi), axis=1)
        if inside.any():
            return True
    return False


def hand_clears_object(
    points_G: np.ndarray, width: float, config: GraspSamplerConfig
) -> bool:
    """True if the hand, opened a little wider than the grasp's ``width``, clears
    the object's surface points (in the grasp frame G) all the way in from the
    pre-grasp, except between the pads, where the object is."""
    open_width = min(width + 2 * config.clearance + 0.01, 2 * panda.FINGER_MAX)
    pads = np.abs(points_G[:, 1]) < open_width / 2
    return not (
        hand_hits_points(points_G[~pads], open_width, sweep=config.pregrasp_distance)
        or hand_hits_points(points_G, open_width, sweep=0.0)
    )


def _frame(y: np.ndarray, z_seed: np.ndarray, centre: np.ndarray) -> np.ndarray:
    z = z_seed - z_seed.dot(y) * y
    z /= np.linalg.norm(z)
    X = np.eye(4)
    X[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    X[:3, 3] = centre
    return X


def usable_on_support(
    X_OG: np.ndarray, width: float, support_z: float, max_rise_deg=MAX_RISE_DEG
) -> bool:
    """Whether a grasp can be made with the object resting on the plane z =
    support_z of O (z up): its approach rises at most ``max_rise_deg`` (negative:
    comes down at least that steeply), and the lowest fingertip corner (9 mm past
    the TCP, pads 2 cm wide) stays TIP_CLEARANCE above the plane."""
    X_OG = np.asarray(X_OG, dtype=float)
    if X_OG[2, 2] > np.sin(np.deg2rad(max_rise_deg)):
        return False
    corners = np.array(
        [
            [sx * 0.01, sy * (width / 2 + 0.018), 0.009]
            for sx in (-1, 1)
            for sy in (-1, 1)
        ]
    )
    tips_z = corners @ X_OG[2, :3] + X_OG[2, 3]
    return bool(tips_z.min() >= support_z + TIP_CLEARANCE)


def sample_antipodal_grasps(
    mesh: trimesh.Trimesh,
    *,
    rng: np.random.Generator,
    config: GraspSamplerConfig,
    support_z: float | None = None,
    candidates: int | None = None,
    across: bool = False,
) -> list[Grasp]:
    """Antipodal grasps of a watertight mesh (in its own frame O), best first.

    Args:
        mesh: The closed mesh in O.
        rng: The random source.
        config: Sampling parameters.
        support_z: If given, only grasps usable on the plane z = support_z of O
            (usable_on_support) are kept, before ranking.
        candidates: Surface points sampled (default config.candidates).
        across: p2 is the first exit of the ray from the mesh that is at least
            config.min_width away (across a cavity: the ray leaves a wall, crosses
            the hollow, enters and leaves the opposite wall), not its first exit.
    """
    if not mesh.is_watertight:
        raise ValueError("grasp sampling needs a watertight mesh")
    seed = int(rng.integers(2**31))
    count = candidates or config.candidates
    p1, faces = trimesh.sample.sample_surface(mesh, count, seed=seed)
    n1 = mesh.face_normals[faces]
    hits, rays, tri = mesh.ray.intersects_location(
        p1 - 1e-5 * n1, -n1, multiple_hits=True
    )
    along: dict[int, list[tuple[float, np.ndarray, int]]] = {}
    for hit, ray, face in zip(hits, rays, tri, strict=True):
        d = float(np.linalg.norm(hit - p1[ray]))
        if d > 1e-4:
            along.setdefault(int(ray), []).append((d, hit, face))
    # The first exit along each ray: the hit nearest to its origin; across, the
    # first far enough of the exits (the ray starts inside: every other hit).
    best: dict[int, tuple[float, np.ndarray, int]] = {}
    for ray, found in along.items():
        exits = sorted(found, key=lambda h: h[0])[:: 2 if across else len(found)]
        if across:
            exits = [h for h in exits if h[0] >= config.min_width] or exits
        best[ray] = exits[0]
    cos_cone = np.cos(np.deg2rad(config.friction_cone_deg))
    surface = trimesh.sample.sample_surface(mesh, 3000, seed=seed + 1)[0]
    grasps = []
    order = rng.permutation(sorted(best))
    for ray in order:
        if len(grasps) >= 2 * config.max_grasps:
            break  # enough to choose the best from
        width, p2, face = best[int(ray)]
        if not config.min_width <= width <= config.max_width:
            continue
        axis = (p2 - p1[ray]) / width
        n2 = mesh.face_normals[face]
        quality = min(float(-n1[ray] @ axis), float(n2 @ axis))
        if quality < cos_cone:
            continue
        centre = (p1[ray] + p2) / 2
        # Try approach directions around the contact line, starting from a random one.
        helper = rng.normal(size=3)
        base = _frame(axis, helper, centre)
        for k in range(config.rolls):
            angle = 2 * np.pi * k / config.rolls
            z = np.cos(angle) * base[:3, 2] + np.sin(angle) * base[:3, 0]
            X_OG = _frame(axis, z, centre)
            points_G = (surface - X_OG[:3, 3]) @ X_OG[:3, :3]
            if not hand_clears_object(points_G, width, config):
                continue
            if support_z is not None and not usable_on_support(X_OG, width, support_z):
                continue
            grasps.append(
                Grasp(X_OG=tuple(map(tuple, X_OG)), width=float(width), quality=quality)
            )
    grasps.sort(key=lambda g: -g.quality)
    return grasps[: config.max_grasps]


def grasp_cache_path(cache_root: Path, source: str) -> Path:
    """Where the annotations of library object ``category/index/seed`` live."""
    name = source.replace("/", "_")
    return cache_root / "grasps" / f"v{ANNOTATION_VERSION}_{name}.json"


def load_or_sample_grasps(
    *,
    mesh: trimesh.Trimesh,
    source: str,
    cache_root: Path,
    config: GraspSamplerConfig | None = None,
) -> list[Grasp]:
    """The annotations from the cache; sampled (seeded by source) if missing. A
    cache hit needs no mesh (``mesh=None``)."""
    config = config or GraspSamplerConfig()
    path = grasp_cache_path(cache_root, source)
    if path.is_file():
        data = json.loads(path.read_text())
        if data.get("config") == dc.asdict(config):
            grasps = [
                Grasp(tuple(map(tuple, g["X_OG"])), g["width"], g["quality"])
                for g in data["grasps"]
            ]
            # Written before the usable-only (or across) pass existed: keep it if
            # it did not need one (or if there is no mesh to sample again from).
            support_z = None if mesh is None else float(mesh.bounds[0][2])
            if mesh is None or (
                (
                    data.get("usable_pass") is not None
                    or not _too_few_usable(grasps, support_z)
                )
                and (
                    data.get("across_pass") is not None
                    or _is_library(source)
                    or not _none_usable(grasps, support_z)
                )
            ):
                return grasps
    if mesh is None:
        raise ValueError(f"no cached grasps of {source} and no mesh to sample them")
    support_z = float(mesh.bounds[0][2])
    rng = np.random.default_rng(list(source.encode()))
    grasps = sample_antipodal_grasps(mesh, rng=rng, config=config)
    usable_pass = _too_few_usable(grasps, support_z)
    if usable_pass:
        grasps = sample_antipodal_grasps(
            mesh,
            rng=rng,
            config=config,
            support_z=support_z,
            candidates=USABLE_PASS_FACTOR * config.candidates,
        )
    across_pass = not _is_library(source) and _none_usable(grasps, support_z)
    if across_pass:
        grasps = sample_antipodal_grasps(
            mesh,
            rng=rng,
            config=config,
            support_z=support_z,
            candidates=USABLE_PASS_FACTOR * config.candidates,
            across=True,
        )
    atomic_write_json(
        path,
        {
            "source": source,
            "config": dc.asdict(config),
            "usable_pass": usable_pass,
            "across_pass": across_pass,
            "grasps": [dc.asdict(g) for g in grasps],
        },
    )
    return grasps


# The open-scene episodes take grasps from above: within 60 deg of straight down.
FROM_ABOVE_RISE_DEG = -30.0


def _is_library(source: str) -> bool:
    """Whether ``source`` is a library provenance ``category/index/seed``."""
    return source.count("/") == 2


def _none_usable(grasps: list[Grasp], support_z: float) -> bool:
    """No grasp from above with the fingertips clear."""
    return not any(
        usable_on_support(g.pose(), g.width, support_z, FROM_ABOVE_RISE_DEG)
        for g in grasps
    )


def _too_few_usable(grasps: list[Grasp], support_z: float) -> bool:
    """Fewer than MIN_USABLE grasps from above with the fingertips clear."""
    usable = sum(
        usable_on_support(g.pose(), g.width, support_z, FROM_ABOVE_RISE_DEG)
        for g in grasps
    )
    return usable < min(MIN_USABLE, len(grasps)) or not grasps


def explain_no_grasp(
    mesh: trimesh.Trimesh, config: GraspSamplerConfig | None = None
) -> str:
    """Why the Panda hand cannot grasp a closed mesh resting on its lowest point in
    O (z up), in one sentence; empty if it has usable grasps."""
    config = config or GraspSamplerConfig()
    rng = np.random.default_rng(0)
    support_z = float(mesh.bounds[0][2])
    grasps = []
    for across in (False, True):
        grasps += sample_antipodal_grasps(
            mesh,
            rng=rng,
            config=config,
            candidates=USABLE_PASS_FACTOR * config.candidates,
            across=across,
        )
    if not _none_usable(grasps, support_z):
        return ""
    height = float(np.ptp(mesh.vertices[:, 2]))
    if grasps:
        return (
            f"every grasp that fits comes from below or puts the fingertips into the "
            f"table (the object is {height * 100:.1f} cm high; the fingertips need "
            f"{TIP_CLEARANCE * 1000:.0f} mm above it)"
        )
    return (
        "no pair of opposite surfaces the hand can close on: none "
        f"{config.min_width * 100:.1f}-{config.max_width * 100:.1f} cm apart with "
        f"normals within the {config.friction_cone_deg:g} deg friction cone and room "
        "for the open fingers (the hand opens to 8 cm)"
    )
