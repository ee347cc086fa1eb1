"""The scene generator: environment types 1-6 for the grasp and place tasks.

``generate_scene(env_type=K, seed=N, task=...)`` is deterministic in its arguments and
config. One attempt:

1. choose the payload from the library: the target (grasp), or the container and the
   held object (place);
2. sample a site and its structure (structures.py) around the payload's footprint;
3. choose obstacles (a mix of primitives and library meshes) and place the payload,
   the held object (on the open table, to be put into the hand by the station) and the
   obstacles one by one, collision-free (Drake signed distances, placement.py);
4. let everything settle briefly under gravity (SAP); the payload must stay put;
5. check the robot at home clears the scene and the Panda reaches the payload from
   the structure's open side without collision (reachability.py);
6. ask the oracle, if one is given, whether it completes the task in the scene (its
   OracleVerdict says why not).

A failed attempt is retried, up to ``max_attempts``; then GenerationError says why.
"""

from __future__ import annotations

import collections
import dataclasses as dc
from collections.abc import Callable
from pathlib import Path

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix

from w2s_drake.scenes import library as lib
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import (
    DecompositionConfig,
    DecompositionError,
    prepare_mesh_file,
)
from w2s_drake.scenes.placement import (
    PlacementWorld,
    collision_points,
    footprint_radius,
    rest_pose,
)
from w2s_drake.scenes.reachability import RobotScene
from w2s_drake.scenes.structures import Region, Site, build_site

TARGET_RGBA = [0.15, 0.75, 0.2, 1.0]
CONTAINER_RGBA = [0.2, 0.45, 0.85, 1.0]
OBSTACLE_RGBA = [0.12, 0.12, 0.14, 1.0]
# Obstacle counts per environment type (inclusive).
OBSTACLE_COUNTS = {1: (1, 3), 2: (4, 10), 3: (1, 4), 4: (1, 4), 5: (0, 3), 6: (0, 2)}
# The band of the table the robot works in: distance of objects from the base, m.
WORKSPACE_RADIUS = (0.25, 0.8)


@dc.dataclass(frozen=True)
class OracleVerdict:
    """What an oracle check says about a scene: completed or not, and why not.

    Truthy iff ``completed``, so a verdict reads like the bool older hooks return.
    """

    completed: bool
    # Which step failed (empty when completed).
    reason: str = ""

    def __bool__(self) -> bool:
        return self.completed


# An oracle gets a generated scene and says whether it completes the task without
# collision: a bool, or an OracleVerdict that also says why not (the generator's
# rejection reasons then name the failed step). A place oracle may also carry
# ``held_object_ok(obj, decomposition) -> bool``, a necessary condition on the held
# object that it checks first (place_scene_check: a grasp from above): the generator
# then redraws a held object that fails it, as it redraws one too wide for the
# container, instead of paying a whole attempt for the oracle to reject it.
Oracle = Callable[[sp.SceneSpec], "bool | OracleVerdict"]


class GenerationError(sp.SceneSpecError):
    """No valid scene after the allowed number of attempts."""


class OracleHookError(RuntimeError):
    """The oracle hook raised: a fault of the hook, not a rejection of the scene
    (so not a GenerationError, which callers that skip unlucky seeds catch)."""


class _RejectedError(Exception):
    """One attempt failed; the message says why."""


@dc.dataclass
class GeneratorConfig:
    """How scenes are generated."""

    # Attempts at a whole scene before giving up.
    max_attempts: int = 25
    # Candidate poses tried per object.
    placement_tries: int = 40
    # Least gap between placed objects, m.
    clearance: float = 0.01
    # Obstacle count range [lo, hi] overriding the env type's (empty: the type's).
    obstacle_count: list[int] = dc.field(default_factory=list)
    # Fraction of obstacles drawn from the library (the rest are primitives).
    mesh_obstacle_fraction: float = 0.5
    # Library split the payload and mesh obstacles come from.
    split: str = "train"
    # Restrict library objects to these categories (empty: all); a kind with none of
    # them listed (e.g. only graspable ones given) uses all of its own.
    categories: list[str] = dc.field(default_factory=list)
    # Library seed of the instances.
    library_seed: int = 0
    # Physics settle: at least settle_s, then on until everything rests (<= 1.2 s);
    # the time step, s; the payload may move / tilt this much.
    settle_s: float = 0.4
    settle_time_step: float = 4e-3
    max_payload_motion: float = 0.02  # m
    max_payload_tilt_deg: float = 10.0
    # Require a collision-free IK solution to the payload (kinematic only if False).
    collision_free_reach: bool = True
    # Skip the robot checks altogether (scenes for other robots).
    check_robot: bool = True
    # A user's own meshes (OBJ paths): the target / the container instead of library
    # objects, and extra obstacles placed in every scene.
    target_mesh: str = ""
    container_mesh: str = ""
    obstacle_meshes: list[str] = dc.field(default_factory=list)
    # coacd parameters and cache for library meshes.
    decomposition: DecompositionConfig = dc.field(default_factory=DecompositionConfig)

    def __post_init__(self):
        if self.split not in lib.SPLITS:
            raise sp.SceneSpecError(f"split: {self.split!r} is not one of {lib.SPLITS}")
        if self.obstacle_count and (
            len(self.obstacle_count) != 2
            or not 0 <= self.obstacle_count[0] <= self.obstacle_count[1]
        ):
            raise sp.SceneSpecError(
                "obstacle_count: need [lo, hi] with 0 <= lo <= hi, got "
                f"{self.obstacle_count}"
            )
        known = set(lib.categories("graspable")) | set(lib.categories("container"))
        unknown = sorted(set(self.categories) - known)
        if unknown:
            raise sp.SceneSpecError(f"categories: unknown library categories {unknown}")
        if self.max_attempts < 1 or self.placement_tries < 1:
            raise sp.SceneSpecError("max_attempts and placement_tries must be >= 1")


def generate_scene(
    *,
    env_type: int,
    seed: int,
    task: str = "grasp",
    config: GeneratorConfig | None = None,
    oracle: Oracle | None = None,
    rejections: collections.Counter[str] | None = None,
    on_rejection: Callable[[int, str], None] | None = None,
) -> sp.SceneSpec:
    """Generates a valid scene of ``env_type`` (see the module docstring).

    Args:
        env_type: 1-6 (DESIGN §4).
        seed: The scene seed; the same arguments give the same scene.
        task: "grasp" or "place".
        config: Generation parameters.
        oracle: Optional; a scene is kept only if ``oracle(scene)`` is truthy.
        rejections: Optional; counts the reasons of this call's rejected attempts
            (the attempts made are their total plus one on success).
        on_rejection: Optional; called as ``on_rejection(attempt, reason)`` for
            every rejected attempt (0-based), as it happens.

    Raises:
        SceneSpecError: an unknown env type or task.
        MeshError: a user mesh (config.target_mesh, ...) is unusable, naming it.
        GenerationError: no valid scene after ``config.max_attempts`` attempts
            (naming every reason, most frequent first, with its count).
        OracleHookError: the oracle hook raised; the attempt and the hook's
            exception named in one line (the exception is its ``__cause__``).

    Example::

        reasons = collections.Counter()
        scene = generate_scene(env_type=2, seed=7, rejections=reasons)
        print(scene.obstacles, reasons.most_common())
    """
    config = config or GeneratorConfig()
    if env_type not in sp.ENV_TYPES:
        raise sp.SceneSpecError(f"env_type: {env_type!r} is not one of {sp.ENV_TYPES}")
    if task not in sp.TASKS:
        raise sp.SceneSpecError(f"task: {task!r} is not one of {sp.TASKS}")
    # The user's meshes first, so that their errors name them (and are not retried).
    user_meshes = [("target_mesh", config.target_mesh)]
    user_meshes += [("container_mesh", config.container_mesh)]
    user_meshes += [
        (f"obstacle_meshes[{i}]", p) for i, p in enumerate(config.obstacle_meshes)
    ]
    for field, path in user_meshes:
        if path:
            prepare_mesh_file(path, config=config.decomposition, field=field)
    rng = np.random.default_rng([seed, env_type, sp.TASKS.index(task)])
    reasons: collections.Counter[str] = (
        rejections if rejections is not None else collections.Counter()
    )
    reasons.clear()
    where = f"env type {env_type}, seed {seed}, task {task}"
    held_ok = getattr(oracle, "held_object_ok", None)
    for attempt in range(config.max_attempts):
        try:
            scene = _attempt(env_type, seed, task, config, rng, held_ok)
            if oracle is not None:
                _ask_oracle(oracle, scene, f"{where}, attempt {attempt}")
            return scene
        except _RejectedError as e:
            reason = str(e)
        except DecompositionError as e:
            # Only library meshes get here: draw others.
            reason = f"a library mesh was rejected ({e})"
        reasons[reason] += 1
        if on_rejection is not None:
            on_rejection(attempt, reason)
    listed = "; ".join(f"{why} ({n}x)" for why, n in reasons.most_common())
    raise GenerationError(
        f"{where}: no valid scene after {config.max_attempts} attempts: {listed}"
    )


def _ask_oracle(oracle: Oracle, scene: sp.SceneSpec, where: str) -> None:
    """Rejects the scene (_RejectedError) unless the oracle completes it; an oracle
    that raises is the hook's failure, not the scene's: OracleHookError."""
    try:
        verdict = oracle(scene)
    except Exception as e:  # any exception of the user's hook is reported as such
        name = getattr(oracle, "__name__", type(oracle).__name__)
        raise OracleHookError(
            f"{where}: the oracle hook {name} raised {type(e).__name__}: {e}"
        ) from e
    if not verdict:
        why = getattr(verdict, "reason", "")
        raise _RejectedError(
            "the oracle failed in the scene" + (f": {why}" if why else "")
        )


@dc.dataclass
class _Item:
    """An object to place: its spec, where it may go and how it may be turned."""

    obj: sp.SceneObject
    regions: list[Region]
    weights: list[float]
    upright: bool  # False: any of the shape's resting faces


def _attempt(env_type, seed, task, config, rng, held_ok=None) -> sp.SceneSpec:
    decomposition = config.decomposition
    # 1. The payload.
    target = _object(
        rng, "graspable", "target", TARGET_RGBA, config, config.target_mesh
    )
    container = None
    if task == "place":
        container = _object(
            rng, "container", "container", CONTAINER_RGBA, config, config.container_mesh
        )
        payload = container
    else:
        payload = target
    points = collision_points(payload.shape, decomposition)
    radius = float(np.linalg.norm(points[:, :2], axis=1).max())
    height = float(np.ptp(points[:, 2]))
    if task == "place":
        target = _fitting_held_object(rng, target, points, config, held_ok)
        height += float(np.ptp(collision_points(target.shape, decomposition)[:, 2]))
    # 2. The site.
    site = build_site(
        env_type, rng, payload_radius=radius, payload_height=height, task=task
    )
    # 3. Obstacles, then placement.
    lo, hi = config.obstacle_count or OBSTACLE_COUNTS[env_type]
    count = int(rng.integers(lo, hi + 1))
    obstacles = [
        _object(rng, "graspable", f"user_obstacle_{i}", OBSTACLE_RGBA, config, path)
        for i, path in enumerate(config.obstacle_meshes)
    ]
    obstacles += [_obstacle(rng, f"obstacle_{i}", config) for i in range(count)]
    scene = sp.SceneSpec(
        env_type=env_type,
        seed=seed,
        task=task,
        target=target,
        obstacles=obstacles,
        structure=site.parts,
        container=container,
    )
    world = PlacementWorld(
        scene, decomposition=decomposition, time_step=config.settle_time_step
    )
    items = [_Item(payload, [site.payload_region], [1.0], upright=True)]
    if task == "place":
        items.append(_Item(target, [_staging_region(site)], [1.0], upright=True))
    items += [
        _Item(o, site.clutter_regions, site.clutter_weights, upright=False)
        for o in obstacles
    ]
    for item in items:
        required = item.obj.source == "user" or any(
            item.obj is o for o in (payload, target)
        )
        if not _place(world, item, site, rng, config) and required:
            raise _RejectedError(f"no collision-free pose for the {item.obj.name}")
        if item.obj is payload and config.check_robot:
            # Reject unreachable sites early, before clutter and physics.
            _check_robot(_payload_only(scene, world, payload), site, rng, config)
    placed = [o for o in obstacles if o.name in world.placed]
    if len(placed) < lo + len(config.obstacle_meshes):
        wanted = lo + len(config.obstacle_meshes)
        raise _RejectedError(
            f"placed only {len(placed)} of at least {wanted} obstacles"
        )
    # 4. Settle.
    X_before = world.pose(payload.name)
    poses = world.settle(config.settle_s)
    _check_settled(X_before, poses[payload.name], config)
    for obj in [target, *placed] + ([container] if container else []):
        X_WO = poses[obj.name]
        if X_WO.translation()[2] < -0.02:
            raise _RejectedError(f"{obj.name} fell off the table while settling")
        obj.X_WO = Transform(X_WO)
    scene.obstacles = placed
    scene.validate()
    # 5. The robot.
    if config.check_robot:
        _check_robot(scene, site, rng, config)
    return scene


def _payload_only(scene, world: PlacementWorld, payload) -> sp.SceneSpec:
    """The scene with the structure and the placed payload only (held object away)."""
    placed = dc.replace(payload, X_WO=Transform(world.pose(payload.name)))
    if scene.task == "grasp":
        return dc.replace(scene, target=placed, obstacles=[])
    away = Transform(RigidTransform([0.0, 0.0, -5.0]))  # under the table, out of reach
    target = dc.replace(scene.target, X_WO=away)
    return dc.replace(scene, target=target, container=placed, obstacles=[])


def _fitting_held_object(
    rng, target, container_points, config, held_ok=None, draws: int = 10
):
    """A held object whose widest width fits the container's opening (resampled),
    and that the oracle's ``held_ok`` (if any) accepts.

    The opening is taken as the container's narrowest outer width less 3 cm of walls;
    the held object's widest horizontal width must be at most 80% of it.
    """
    opening = lib.horizontal_widths(container_points)[0] - 0.03
    for _ in range(draws):
        widest = lib.horizontal_widths(
            collision_points(target.shape, config.decomposition)
        )
        if widest[1] <= 0.8 * opening and (
            held_ok is None or held_ok(target, config.decomposition)
        ):
            return target
        if config.target_mesh:
            break
        target = _object(rng, "graspable", "target", TARGET_RGBA, config)
    if held_ok is None:
        raise _RejectedError("no held object fits the container's opening")
    raise _RejectedError(
        "no held object fits the container's opening with a grasp the oracle holds"
    )


def _object(rng, kind, name, rgba, config, user_mesh: str = "") -> sp.SceneObject:
    """A library instance of ``kind``, or the user's mesh when one is given."""
    if not user_mesh:
        return _library_object(rng, kind, name, rgba, config)
    path = str(Path(user_mesh).resolve())
    field = f"{name} mesh"
    prepared = prepare_mesh_file(path, config=config.decomposition, field=field)
    mass = float(np.clip(lib.DENSITY * prepared.volume, *lib.MASS_RANGE))
    return sp.SceneObject(
        name=name, shape=sp.Mesh(path=path), mass=mass, rgba=list(rgba), source="user"
    )


def _library_object(rng, kind, name, rgba, config) -> sp.SceneObject:
    instance = lib.sample_object(
        rng,
        kind=kind,
        split=config.split,
        seed=config.library_seed,
        only=config.categories,
    )
    return instance.scene_object(name=name, rgba=rgba, config=config.decomposition)


def _obstacle(rng, name: str, config: GeneratorConfig) -> sp.SceneObject:
    """A random obstacle: a library mesh or a primitive of random size."""
    shade = rng.uniform(0.0, 0.12)
    rgba = [
        OBSTACLE_RGBA[0] + shade,
        OBSTACLE_RGBA[1] + shade,
        OBSTACLE_RGBA[2] + shade,
        1.0,
    ]
    if rng.random() < config.mesh_obstacle_fraction:
        return _library_object(rng, "graspable", name, rgba, config)
    kind = rng.choice(["box", "cylinder", "sphere"], p=[0.45, 0.4, 0.15])
    if kind == "box":
        shape = sp.Box(size=rng.uniform([0.03, 0.03, 0.04], [0.1, 0.12, 0.18]).tolist())
        volume = float(np.prod(shape.size))
    elif kind == "cylinder":
        shape = sp.Cylinder(
            radius=float(rng.uniform(0.02, 0.05)), length=float(rng.uniform(0.05, 0.2))
        )
        volume = np.pi * shape.radius**2 * shape.length
    else:
        shape = sp.Sphere(radius=float(rng.uniform(0.02, 0.045)))
        volume = 4 / 3 * np.pi * shape.radius**3
    mass = float(np.clip(lib.DENSITY * volume, *lib.MASS_RANGE))
    return sp.SceneObject(name=name, shape=shape, mass=mass, rgba=rgba)


def _rotation(rng, shape, upright: bool) -> RotationMatrix:
    """A random resting orientation: a yaw, after a random face down if allowed."""
    yaw = RotationMatrix.MakeZRotation(rng.uniform(-np.pi, np.pi))
    if upright or isinstance(shape, (sp.Sphere, sp.Mesh)):
        return yaw
    if isinstance(shape, sp.Cylinder):
        lying = rng.random() < 0.35
        return yaw @ RotationMatrix.MakeXRotation(np.pi / 2) if lying else yaw
    # A box: one of its three axes up.
    tilt = [RotationMatrix(), RotationMatrix.MakeXRotation(np.pi / 2)]
    tilt.append(RotationMatrix.MakeYRotation(np.pi / 2))
    return yaw @ tilt[int(rng.integers(3))]


def _place(world: PlacementWorld, item: _Item, site: Site, rng, config) -> bool:
    """Tries random poses of one object in its regions; True once one is kept."""
    points = collision_points(item.obj.shape, config.decomposition)
    weights = np.asarray(item.weights) / np.sum(item.weights)
    for _ in range(config.placement_tries):
        region = item.regions[int(rng.choice(len(item.regions), p=weights))]
        R_WO = site.X_WS.rotation() @ _rotation(rng, item.obj.shape, item.upright)
        # Keep the footprint inside the region (its radius in the region's frame S).
        p_S = region.sample(rng, footprint_radius(points, R_WO))
        if p_S is None:
            continue
        p_W = site.X_WS @ p_S
        if not WORKSPACE_RADIUS[0] <= np.linalg.norm(p_W[:2]) <= WORKSPACE_RADIUS[1]:
            continue
        if region.support == "table" and not _on_table(
            p_W, footprint_radius(points, R_WO)
        ):
            continue
        X_WO = rest_pose(points, R_WO, p_W[:2], p_W[2])
        if world.try_pose(
            item.obj.name, X_WO, support=region.support, clearance=config.clearance
        ):
            return True
    return False


def _on_table(p_W, radius: float) -> bool:
    table = sp.Table()
    (cx, cy), (sx, sy, _) = table.center_xy, table.size
    return abs(p_W[0] - cx) + radius < sx / 2 and abs(p_W[1] - cy) + radius < sy / 2


def _staging_region(site: Site) -> Region:
    """Where the held object waits (place task): the table beside the robot, in S."""
    side = -1.0 if site.X_WS.translation()[1] > 0 else 1.0
    center_W = np.array([0.3, side * 0.42, 0.0])
    p_S = site.X_WS.inverse() @ center_W
    return Region(x=(p_S[0] - 0.08, p_S[0] + 0.08), y=(p_S[1] - 0.08, p_S[1] + 0.08))


def _check_settled(X_before: RigidTransform, X_after: RigidTransform, config) -> None:
    moved = np.linalg.norm(X_after.translation() - X_before.translation())
    R = X_before.rotation().inverse() @ X_after.rotation()
    tilt = np.degrees(np.arccos(np.clip(R.matrix()[2, 2], -1.0, 1.0)))
    if moved > config.max_payload_motion or tilt > config.max_payload_tilt_deg:
        raise _RejectedError(
            f"the payload did not rest (moved {moved * 100:.1f} cm, "
            f"tilted {tilt:.0f} deg)"
        )


def _check_robot(scene: sp.SceneSpec, site: Site, rng, config) -> None:
    """Rejects scenes the robot at home overlaps, or whose payload it cannot reach."""
    robot = RobotScene(scene, decomposition=config.decomposition)
    hits = robot.robot_interpenetrations()
    if hits:
        a, b, _ = hits[0]
        raise _RejectedError(f"the robot at home overlaps the scene ({a} and {b})")
    result = robot.reach(
        reach_point(scene, config.decomposition),
        approach_W=site.approach_W,
        cone=site.approach_cone,
        rng=rng,
        margin=0.005 if config.collision_free_reach else None,
        allow_touching=scene.target.name if scene.task == "grasp" else None,
    )
    if not result.reachable:
        raise _RejectedError("the Panda cannot reach the payload from the open side")


def reach_point(
    scene: sp.SceneSpec, decomposition: DecompositionConfig | None = None
) -> np.ndarray:
    """Where the TCP must get to: the target's centre, or 8 cm above the container's.

    Uses the centre of the object's bounding box (from its collision geometry).
    """
    obj = scene.container if scene.task == "place" else scene.target
    X_WO = obj.X_WO.GetDeterministicValue()
    points_W = X_WO @ collision_points(obj.shape, decomposition).T
    center = (points_W.min(axis=1) + points_W.max(axis=1)) / 2
    if scene.task == "place":
        center[2] = points_W[2].max() + 0.08
    return center
