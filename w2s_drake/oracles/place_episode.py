"""Place-oracle episodes: a held object is put into a container on the open table.

The object starts in the hand at one of its physics-validated grasps, the gripper
closed on it with the station's force limit; the scene settles for 0.3 s, then the
oracle moves above the container (keeping the hand's orientation), lowers the object
until its bottom is 2 cm above the container floor and opens; the arm retreats 10 cm.
"""

import copy
import time

import numpy as np
import trimesh
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.oracles.episode_setup import (
    UNUSABLE_OBJECT,
    EpisodeSetupError,
    open_grasp_scene,
    oracle_diff_ik,
    oracle_reaches,
    start_ik,
    table_object,
    world_grasps,
)
from w2s_drake.oracles.grasp_annotations import load_or_sample_grasps
from w2s_drake.oracles.grasp_validation import GraspValidityCache, iter_valid_grasps
from w2s_drake.oracles.waypoint_oracle import WaypointOracle, place_waypoints
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.placement import collision_points
from w2s_drake.scenes.scene_models import find_interpenetrations
from w2s_drake.skills.skill_episode import execute_skill_episode
from w2s_drake.skills.skill_execution import ExecutionConfig
from w2s_drake.skills.start_pose import start_pose
from w2s_drake.station.outcome import ContainerGeometry, placed_in_container
from w2s_drake.station.station import MakeRobotDiagram, SetPandaPositions

CONTAINER_RGBA = [0.2, 0.45, 0.85, 1.0]
HELD_RGBA = [0.85, 0.55, 0.15, 1.0]
CONTAINER_RADIUS = (0.45, 0.62)
CONTAINER_BEARING = (-0.5, 0.5)
RELEASE_HEIGHT = 0.02
RIM_CLEARANCE = 0.04
# The fingers release no lower than this above the container's rim, m.
FINGER_RIM_CLEARANCE = 0.015


# The held object's grasps come from within this angle of straight down (it then
# hangs below the hand), rad.
HELD_GRASP_TILT = np.deg2rad(30)


# Spacing of the downward ray grid that finds a container's cavity, m.
CAVITY_GRID = 0.01


def _first_hits_z(mesh: trimesh.Trimesh, xy: np.ndarray, z0: float) -> np.ndarray:
    """Height of the first surface below each (x, y) from z0 down; NaN where none."""
    origins = np.c_[xy, np.full(len(xy), z0)]
    directions = np.tile([0.0, 0.0, -1.0], (len(xy), 1))
    hits, rays, _ = mesh.ray.intersects_location(origins, directions)
    first = np.full(len(xy), np.nan)
    # The first hit from above is the highest one on its ray.
    np.fmax.at(first, rays, hits[:, 2])
    return first


def container_geometry(mesh: trimesh.Trimesh) -> ContainerGeometry:
    """Cavity centre, inner footprint, floor and rim of an upright container mesh.

    The cavity is where a ray cast straight down first meets the mesh in the lower
    half of its height (rims, walls and handles are met high up); its centroid is the
    cavity's centre, which is not K's origin (the bounding-box centre) for a
    container with a handle, such as a pan. The floor is the first hit below that
    centre, the inner walls the first hits outwards from it just above the floor.
    """
    (x0, y0, bottom), (x1, y1, top) = mesh.bounds
    # A grid symmetric about K's origin, so a symmetric container's centre is 0.
    n = int(np.ceil(max(-x0, x1, -y0, y1) / CAVITY_GRID))
    ticks = CAVITY_GRID * np.arange(-n, n + 1)
    xy = np.stack(np.meshgrid(ticks, ticks), axis=-1).reshape(-1, 2)
    first = _first_hits_z(mesh, xy, top + 0.05)
    inside = first < (bottom + top) / 2
    if not inside.any():
        raise sp.SceneSpecError("container: no cavity seen from above")
    centre = xy[inside].mean(axis=0)
    floor = float(_first_hits_z(mesh, centre[None], top + 0.05)[0])
    if np.isnan(floor):
        raise sp.SceneSpecError("container: no floor below its cavity's centre")
    origin = [centre[0], centre[1], floor + 0.01]
    half = []
    for direction in ([1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]):
        wall, _, _ = mesh.ray.intersects_location([origin], [direction])
        if len(wall):
            half.append(float(np.min(np.abs((wall - origin) @ direction))))
        else:
            half.append(float(np.abs(mesh.bounds[:, 0]).max()))
    hx, hy = min(half[0], half[1]), min(half[2], half[3])
    return ContainerGeometry(
        inner_half_xy=(0.85 * hx, 0.85 * hy),
        rim_z=float(top),
        floor_z=floor,
        centre_xy=(float(centre[0]), float(centre[1])),
    )


def clear_width(points_O: np.ndarray, X_GO: RigidTransform, width: float) -> float:
    """The smallest opening at which the finger pads clear the object's points
    (the mesh is wider than the antipodal pair elsewhere on the pads), plus 1 mm."""
    p_G = points_O @ X_GO.rotation().matrix().T + X_GO.translation()
    on_pads = (np.abs(p_G[:, 0]) <= 0.011) & (p_G[:, 2] >= -0.046) & (p_G[:, 2] <= 0.01)
    needed = 2 * float(np.abs(p_G[on_pads, 1]).max()) if on_pads.any() else width
    return float(min(max(needed, width) + 0.002, 2 * panda.FINGER_MAX))


def held_grasp(rng, split, decomposition, config, user=None):
    """(instance, object, X_OG, width): a library object (or the ``user``'s) on the
    open table and one of its validated grasps within HELD_GRASP_TILT of straight
    down (validated in an open grasp scene, as for the grasp oracle); None if no
    object of ``config.max_object_tries`` has one."""

    for _ in range(config.max_object_tries):
        try:
            scene, instance = open_grasp_scene(
                rng, split=split, decomposition=decomposition, user=user
            )
        except UNUSABLE_OBJECT:
            continue
        cache = decomposition.cache_root()
        grasps = load_or_sample_grasps(
            mesh=instance.mesh(), source=instance.source, cache_root=cache
        )
        X_WO = scene.target.X_WO.GetDeterministicValue()
        # Verdicts of this scene only: the episode is a function of its spec.
        validity = GraspValidityCache(cache, instance.source, scene=scene)
        # Near-vertical grasps only: the object then hangs below the hand.
        vertical = (
            c
            for c in world_grasps(grasps, X_WO)
            if c[1].rotation().col(2)[2] <= -np.cos(HELD_GRASP_TILT)
        )
        for index, X_WG in iter_valid_grasps(
            vertical,
            scene=scene,
            widths=[g.width for g in grasps],
            cache=validity,
            max_validations=config.max_grasp_validations,
            decomposition=decomposition,
            validate=config.validate_grasps,
        ):
            return instance, scene.target, X_WO.inverse() @ X_WG, grasps[index].width
    return None


def _place_scene(rng, spec, config, decomposition):

    reasons = []
    for _ in range(config.max_object_tries):
        held = held_grasp(
            rng, spec.split, decomposition, config, user=spec.target_object
        )
        if held is None:
            raise EpisodeSetupError("no held object with a validated grasp")
        try:
            return _place_start(rng, spec, config, decomposition, held)
        except EpisodeSetupError as e:
            reasons.append(str(e))
    raise EpisodeSetupError("; ".join(reasons))


def _place_start(rng, spec, config, decomposition, held):

    held_instance, held_obj, X_OG, width = held
    try:
        container, box = table_object(
            rng,
            kind="container",
            name="container",
            rgba=CONTAINER_RGBA,
            split=spec.split,
            radius=CONTAINER_RADIUS,
            bearing=CONTAINER_BEARING,
            decomposition=decomposition,
            user=spec.container_object,
        )
    except UNUSABLE_OBJECT as e:
        raise EpisodeSetupError(str(e)) from e
    X_WK = container.X_WO.GetDeterministicValue()
    geometry = container_geometry(box.mesh())
    held_points = collision_points(held_obj.shape, decomposition)
    X_GO = X_OG.inverse()
    width = clear_width(held_points, X_GO, width)
    diff_ik = oracle_diff_ik()
    for _ in range(config.max_start_tries):
        X_WE0 = start_pose(rng, X_WK.translation())
        X_WO = X_WE0 @ X_GO
        bottom = float(
            (held_points @ X_WO.rotation().matrix().T + X_WO.translation())[:, 2].min()
        )
        rim_W = X_WK.translation()[2] + geometry.rim_z
        if bottom < rim_W + 0.03:
            continue
        held_obj.rgba = HELD_RGBA
        scene = held_in_hand(
            sp.SceneSpec(
                env_type=0,
                seed=spec.seed,
                task="place",
                target=held_obj,
                container=container,
            ),
            X_WE0,
            X_GO,
        )
        robot, model = MakeRobotDiagram(
            scene=scene, static_objects=True, decomposition=decomposition
        )
        q0 = start_ik(robot, model, X_WE0, gripper_width=width, limit_margin=0.0)
        if q0 is None:
            continue
        context = robot.CreateDefaultContext()
        plant_context = robot.plant().GetMyMutableContextFromRoot(context)
        SetPandaPositions(
            plant=robot.plant(),
            plant_context=plant_context,
            model=model,
            q=q0,
            gripper_width=width,
        )
        if find_interpenetrations(robot.plant(), plant_context, tolerance=2e-3):
            continue  # the arm folded onto itself or onto the object
        # The oracle must get to its release from here without running into a
        # joint limit (a start near one can leave the straight path unreachable).
        policy = WaypointOracle(
            place_oracle_waypoints(X_WE0, X_WK, X_GO, held_points, geometry, width),
            config.oracle,
        )
        if not oracle_reaches(diff_ik, policy, q0):
            continue
        return scene, held_instance, box, X_WE0, q0, width, geometry, X_GO, held_points
    raise EpisodeSetupError(
        f"{box.source}: no reachable start holding {held_instance.source}"
    )


def place_oracle_waypoints(X_WE0, X_WK, X_GO, held_points, geometry, width) -> list:
    """The place oracle's waypoints from start X_WE0 over container K (at X_WK)."""
    X_WO0 = X_WE0 @ X_GO
    p_W = held_points @ X_WO0.rotation().matrix().T + X_WO0.translation()
    below = float(X_WE0.translation()[2] - p_W[:, 2].min())
    # Put the object's centre, not the TCP, over the container's centre.
    offset_xy = X_WO0.translation()[:2] - X_WE0.translation()[:2]
    p_floor = X_WK @ np.array([*geometry.centre_xy, geometry.floor_z])
    p_floor[:2] -= offset_xy
    # The fingers' lowest corner below the TCP, at the start orientation (kept).
    corners_E = np.array(
        [
            [sx * 0.01, sy * (width / 2 + 0.018), 0.009]
            for sx in (-1, 1)
            for sy in (-1, 1)
        ]
    )
    hand_below = float(-(corners_E @ X_WE0.rotation().matrix().T)[:, 2].min())
    rim_W = X_WK.translation()[2] + geometry.rim_z
    return place_waypoints(
        X_WE0=X_WE0,
        p_WK_floor=p_floor,
        object_bottom_below_tcp=below,
        rim_clearance_z=rim_W + RIM_CLEARANCE,
        release_height=RELEASE_HEIGHT,
        min_tcp_z=rim_W + FINGER_RIM_CLEARANCE + hand_below,
    )


def run_place_oracle_episode(
    spec: EpisodeSpec, config, *, video_path: str | None = None, policy=None
) -> EpisodeRecord:
    """The place oracle's episode (see the module docstring); ``policy`` replaces
    the oracle in the same episode."""

    timings: dict[str, float] = {}
    start = time.perf_counter()
    rng = np.random.default_rng([spec.seed, 0x9A])
    decomposition = config.decomposition
    scene, held, box, X_WE0, q0, width, geometry, X_GO, held_points = _place_scene(
        rng, spec, config, decomposition
    )
    timings["setup_s"] = time.perf_counter() - start
    X_WK = scene.container.X_WO.GetDeterministicValue()
    waypoints = place_oracle_waypoints(X_WE0, X_WK, X_GO, held_points, geometry, width)

    return execute_place_episode(
        spec=spec,
        scene=scene,
        q0=q0,
        policy=policy or WaypointOracle(waypoints, config.oracle),
        object_source=f"{held.source}->{box.source}",
        timings=timings,
        width=width,
        geometry=geometry,
        held_points=held_points,
        video_path=video_path,
        decomposition=decomposition,
    )


def held_in_hand(
    scene: sp.SceneSpec, X_WE: RigidTransform, X_EO: RigidTransform
) -> sp.SceneSpec:
    """A copy of the place ``scene`` with its held object (the target) in the hand:
    at X_WE @ X_EO, the TCP at X_WE and the object in the TCP's frame at X_EO (the
    grasp kept). Where every place episode sets its held object up before the
    simulation starts (the open episodes, the scene check, run_episode from any
    start); the fingers are closed on it by the episode (initial width)."""
    scene = copy.deepcopy(scene)
    scene.require_target("the held object").X_WO = Transform(X_WE @ X_EO)
    return scene


def held_at_configuration(
    scene: sp.SceneSpec, q: np.ndarray, X_EO: RigidTransform
) -> sp.SceneSpec:
    """held_in_hand with the TCP where the arm's joint angles ``q`` (7, rad) put it
    (forward kinematics of the station's Panda): the scene to start a place episode
    from q, or a reach that starts at q."""
    q = np.asarray(q, dtype=float)
    if q.shape != (7,) or not np.all(np.isfinite(q)):
        raise ValueError(f"q: need 7 finite joint angles, got {q.tolist()}")
    return held_in_hand(scene, oracle_diff_ik().tcp_pose(q), X_EO)


def place_judge(X_WK: RigidTransform, held_points, geometry: ContainerGeometry):
    """The place episode's judge (SkillEpisodeRunner): the held object (points
    ``held_points`` in its frame) at rest in container K at X_WK (station/outcome)."""

    def judge(station, plant_context, speed):
        body = station.plant.get_body(station.scene_bodies.target)
        X_KO = X_WK.inverse() @ body.EvalPoseInWorld(plant_context)
        bottom = float((held_points @ X_KO.rotation().matrix().T)[:, 2].min())
        return placed_in_container(
            X_KO @ body.default_com(),
            bottom + X_KO.translation()[2],
            geometry,
            speed=speed,
        )

    return judge


def execute_place_episode(
    *,
    spec,
    scene,
    q0,
    policy,
    object_source,
    timings,
    width,
    geometry,
    held_points,
    video_path=None,
    decomposition=None,
) -> EpisodeRecord:
    """One place episode from q0, the scene's target (the held object) in the hand
    closed to ``width``, judged by place_judge; ``decomposition``: the coacd
    settings and cache of the scene's meshes."""
    X_WK = scene.container.X_WO.GetDeterministicValue()
    return execute_skill_episode(
        spec=spec,
        scene=scene,
        q0=q0,
        policy=policy,
        object_source=object_source,
        timings=timings,
        # Open just enough for the pads to clear the object (the closed command
        # grips it at the start).
        initial_width=width,
        execution=ExecutionConfig(task="place", settle_s=0.3),
        judge=place_judge(X_WK, held_points, geometry),
        video_path=video_path,
        decomposition=decomposition,
    )
