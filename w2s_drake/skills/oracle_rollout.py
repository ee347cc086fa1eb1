"""One oracle episode from a picklable EpisodeSpec: open tabletop scene, start pose
close to the target with the camera on it, the scripted expert through the shared
skill execution, and the outcome (DESIGN §5). Workers call run_oracle_episode; it
builds its own Drake diagrams, so nothing unpicklable crosses processes.
"""

import dataclasses as dc
import hashlib
import time

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.analysis import Simulator

from w2s_drake.diagrams import (
    MakeRobotDiagram,
    MakeSkillDiagram,
    MakeStation,
    StationConfig,
    video_camera,
)
from w2s_drake.evaluation.outcome import ContactMonitor, grasp_succeeded
from w2s_drake.robot import panda
from w2s_drake.robot.inverse_kinematics import IkError, solve_tcp_ik
from w2s_drake.scenes import library as lib
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig, DecompositionError
from w2s_drake.scenes.mesh import mesh_hash
from w2s_drake.scenes.placement import (
    UnstableRestError,
    collision_points,
    rest_pose,
    settled_on_table,
)
from w2s_drake.skills.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.skills.grasp_annotations import Grasp, load_or_sample_grasps
from w2s_drake.skills.grasp_validation import (
    PREGRASP,
    GraspValidityCache,
    iter_valid_grasps,
)
from w2s_drake.skills.oracles import (
    OracleConfig,
    WaypointOracle,
    grasp_waypoints,
    order_grasps,
)
from w2s_drake.skills.skill_execution import (
    ExecutionConfig,
    SkillExecutor,
    TcpDiffIk,
    kinematic_dry_run,
)
from w2s_drake.skills.start_pose import (
    approach_start_pose,
    camera_sees,
)

TARGET_RGBA = [0.15, 0.75, 0.2, 1.0]
# Where open-scene targets are placed: distance from the base (m), bearing (rad).
TARGET_RADIUS = (0.42, 0.62)
TARGET_BEARING = (-0.6, 0.6)
# Why a drawn library object is unusable, and the episode draws another: it does not
# come to rest on the table, or coacd crashes on its mesh (a few ring_stack meshes).
UNUSABLE_OBJECT = (UnstableRestError, DecompositionError)
# Largest tilt of an object as it is put down on the table, rad.
PLACEMENT_TILT = np.deg2rad(2.0)


# An object slower than this is at rest, m/s; how long a placed object may take to
# come to rest after the retreat, s (objects rock in bowls and roll in trays).
REST_SPEED = 0.01
REST_WAIT_S = 5.0
REST_WINDOW_S = 0.2


class EpisodeSetupError(RuntimeError):
    """The episode could not be set up (no grasp, no reachable start)."""


def table_object(
    rng: np.random.Generator,
    *,
    kind: str,
    name: str,
    rgba: list[float],
    split: str,
    radius: tuple[float, float],
    bearing: tuple[float, float],
    decomposition: DecompositionConfig,
) -> tuple[sp.SceneObject, lib.LibraryObject]:
    """A random library object of ``kind`` standing upright on the table with a
    random yaw, at a random distance (m) and bearing (rad) from the robot base."""
    instance = lib.sample_object(rng, kind=kind, split=split)
    obj = instance.scene_object(name=name, rgba=rgba, config=decomposition)
    points = collision_points(obj.shape, decomposition)
    r, phi = rng.uniform(*radius), rng.uniform(*bearing)
    # Put down with a small placement error (up to PLACEMENT_TILT) so that an
    # object upright in an unstable pose falls over before the episode, not in it.
    axis = rng.uniform(-np.pi, np.pi)
    tilt = RotationMatrix(
        AngleAxis(rng.uniform(0, PLACEMENT_TILT), [np.cos(axis), np.sin(axis), 0.0])
    )
    R_WO = tilt @ RotationMatrix.MakeZRotation(rng.uniform(-np.pi, np.pi))
    obj.X_WO = Transform(
        rest_pose(points, R_WO, (r * np.cos(phi), r * np.sin(phi)), 0.0)
    )
    obj.X_WO = Transform(settled_on_table(obj, decomposition=decomposition))
    return obj, instance


def open_grasp_scene(
    rng: np.random.Generator, *, split: str, decomposition: DecompositionConfig
) -> tuple[sp.SceneSpec, lib.LibraryObject]:
    """A target from the library, upright with a random yaw, alone on the table."""
    target, instance = table_object(
        rng,
        kind="graspable",
        name="target",
        rgba=TARGET_RGBA,
        split=split,
        radius=TARGET_RADIUS,
        bearing=TARGET_BEARING,
        decomposition=decomposition,
    )
    scene = sp.SceneSpec(env_type=0, seed=0, task="grasp", target=target)
    return scene, instance


def world_grasps(
    grasps: list[Grasp], X_WO: RigidTransform
) -> list[tuple[int, RigidTransform]]:
    """Grasps usable on the table: from above (within 60 degrees of straight down),
    fingertips and pre-grasp clear of the table; both finger orderings."""
    out = []
    flip = RigidTransform(RotationMatrix.MakeZRotation(np.pi))
    for i, grasp in enumerate(grasps):
        X_WG = X_WO @ RigidTransform(grasp.pose())
        z = X_WG.rotation().col(2)
        if z[2] > -np.cos(np.deg2rad(60)):
            continue
        # Lowest fingertip corner: fingertips are 9 mm past the TCP, pads 2 cm wide.
        tips = [
            X_WG @ np.array([sx * 0.01, sy * (grasp.width / 2 + 0.018), 0.009])
            for sx in (-1, 1)
            for sy in (-1, 1)
        ]
        if min(p[2] for p in tips) < 0.004:
            continue
        out.append((i, X_WG))
        out.append((i, X_WG @ flip))
    return out


@dc.dataclass(frozen=True)
class RolloutConfig:
    """Oracle episode settings."""

    oracle: OracleConfig = OracleConfig()
    max_object_tries: int = 12
    max_start_tries: int = 12
    max_grasp_validations: int = 4


def run_oracle_episode(
    spec: EpisodeSpec,
    config: RolloutConfig | None = None,
    *,
    video_path: str | None = None,
    policy=None,
) -> EpisodeRecord:
    """Runs one scripted-expert episode; see the module docstring. With
    ``video_path`` (.mp4) the episode is also filmed by the scene camera. With a
    ``policy`` (a SkillPolicy, e.g. a learnt skill) that policy runs instead of the
    oracle in the very same episode: scene, start and sensor noise."""
    config = config or RolloutConfig()
    if spec.task != "grasp":
        from w2s_drake.skills.place_rollout import run_place_oracle_episode

        return run_place_oracle_episode(
            spec, config, video_path=video_path, policy=policy
        )
    timings: dict[str, float] = {}
    start = time.perf_counter()
    rng = np.random.default_rng([spec.seed, 0xD3])
    decomposition = DecompositionConfig()
    setup = _grasp_setup(rng, spec, config, decomposition)
    timings["setup_s"] = time.perf_counter() - start
    scene, instance, X_WG, q0 = setup
    record = execute_skill_episode(
        spec=spec,
        scene=scene,
        q0=q0,
        policy=policy or WaypointOracle(grasp_waypoints(X_WG, PREGRASP), config.oracle),
        object_source=instance.source,
        timings=timings,
        video_path=video_path,
    )
    return record


def _grasp_setup(rng, spec, config, decomposition):
    reasons = []
    for _ in range(config.max_object_tries):
        try:
            scene, instance = open_grasp_scene(
                rng, split=spec.split, decomposition=decomposition
            )
        except UNUSABLE_OBJECT as e:
            reasons.append(str(e))
            continue
        mesh = lib.LibraryObject.mesh(instance)
        cache = decomposition.cache_root()
        grasps = load_or_sample_grasps(
            mesh=mesh, source=instance.source, cache_root=cache
        )
        X_WO = scene.target.X_WO.GetDeterministicValue()
        candidates = world_grasps(grasps, X_WO)
        if not candidates:
            reasons.append(f"{instance.source}: no grasp from above")
            continue
        validity = GraspValidityCache(cache, instance.source)
        found = _grasp_and_start(rng, scene, candidates, grasps, mesh, validity, config)
        if found is not None:
            scene.seed = spec.seed
            return scene, instance, *found
        reasons.append(
            f"{instance.source}: no grasp that survived physics validation has a"
            " reachable start"
        )
    raise EpisodeSetupError("; ".join(reasons))


def _grasp_and_start(rng, scene, candidates, grasps, mesh, validity, config):
    """(X_WG, q0): the first physically valid grasp among ``candidates`` in the
    oracle's preference order that has a reachable approach start, and that start;
    None if none has."""
    robot, model = MakeRobotDiagram(scene=scene, static_objects=True)
    p_WCom = scene.target.X_WO.GetDeterministicValue() @ mesh.center_mass
    # The grasp is chosen before the start, as from a nominal start: the hand in its
    # home orientation 30 cm above the centre of mass.
    X_WNominal = RigidTransform(
        _home_tcp_rotation(robot, model), p_WCom + [0.0, 0.0, 0.3]
    )
    candidates = order_grasps(candidates, p_WCom=p_WCom, X_WE0=X_WNominal)
    diff_ik = oracle_diff_ik()
    for _, X_WG in iter_valid_grasps(
        candidates,
        scene=scene,
        widths=[g.width for g in grasps],
        cache=validity,
        max_validations=config.max_grasp_validations,
    ):
        q0 = _approach_start(rng, robot, model, X_WG, p_WCom, diff_ik, config)
        if q0 is not None:
            return X_WG, q0
    return None


def oracle_diff_ik() -> TcpDiffIk:
    """The arm alone with the skill execution's diff IK, for oracle dry runs."""
    robot, model = MakeRobotDiagram(scene=None)
    return TcpDiffIk(plant=robot.plant(), model=model, dt=1 / 30, velocity_scale=0.5)


def oracle_reaches(diff_ik, policy, q0, *, limit_margin: float | None = None) -> bool:
    """True if the oracle ``policy``, run kinematically from q0, gets to its gripper
    action (its straight-line path does not run into a joint limit); with
    ``limit_margin``, also only if it ends that many rad inside every joint limit."""
    reached, q = kinematic_dry_run(diff_ik=diff_ik, policy=policy, q0=q0, max_steps=200)
    if not reached or limit_margin is None:
        return reached
    m = limit_margin
    return bool(np.all(q > panda.Q_LOWER + m) and np.all(q < panda.Q_UPPER - m))


def _oracle_reaches(diff_ik, X_WG, q0, config) -> bool:
    """oracle_reaches for the grasp oracle at X_WG. Arriving pressed against a limit
    leaves no room to correct for tracking error, hence the 0.1 rad margin."""
    policy = WaypointOracle(grasp_waypoints(X_WG, PREGRASP), config.oracle)
    return oracle_reaches(diff_ik, policy, q0, limit_margin=0.1)


def start_ik(
    robot,
    model,
    X_WE,
    *,
    gripper_width=2 * panda.FINGER_MAX,
    min_distance=None,
    limit_margin=0.2,
):
    """Joint angles for a start pose (2 mm, 0.03 rad), or None when IK fails or the
    solution is within ``limit_margin`` rad of a joint limit (too close to move
    freely from)."""
    try:
        q = solve_tcp_ik(
            robot=robot,
            model=model,
            X_WTcp=X_WE,
            q_seed=panda.Q_HOME,
            position_tolerance=2e-3,
            angle_tolerance=0.03,
            gripper_width=gripper_width,
            min_distance=min_distance,
        )
    except IkError:
        return None
    margin = limit_margin
    if np.any(q < panda.Q_LOWER + margin) or np.any(q > panda.Q_UPPER - margin):
        return None
    return q


def _home_tcp_rotation(robot, model) -> RotationMatrix:
    plant = robot.plant()
    context = plant.CreateDefaultContext()
    q = plant.GetPositions(context)
    q[panda.arm_joint_indices(plant, model.instance)] = panda.Q_HOME
    plant.SetPositions(context, q)
    tcp = plant.GetFrameByName(model.tcp_frame, model.instance)
    return tcp.CalcPoseInWorld(context).rotation()


def _approach_start(rng, robot, model, X_WG, p_WT, diff_ik, config):
    """Joint angles of a start from approach_start_pose for grasp X_WG: at least
    12 cm above the table, the target's centre p_WT in view, IK-reachable clear of
    the scene, and the oracle's path from it reaches the grasp; None if no try of
    config.max_start_tries gives one."""
    for _ in range(config.max_start_tries):
        X_WE = approach_start_pose(rng, X_WG, PREGRASP)
        if X_WE.translation()[2] < 0.12 or not camera_sees(X_WE, p_WT):
            continue
        q = start_ik(robot, model, X_WE, min_distance=0.01)
        if q is not None and _oracle_reaches(diff_ik, X_WG, q, config):
            return q
    return None


def execute_skill_episode(
    *,
    spec: EpisodeSpec,
    scene: sp.SceneSpec,
    q0: np.ndarray,
    policy,
    object_source: str,
    timings: dict[str, float],
    initial_width: float | None = None,
    execution: ExecutionConfig | None = None,
    judge=None,
    video_path: str | None = None,
) -> EpisodeRecord:
    """Runs ``policy`` through the skill execution in the station from q0 and judges
    the outcome. Shared by oracles, learnt skills and baselines. ``judge(station,
    plant_context, speed) -> (success, reason)`` decides a place episode; speed is
    the object's mean speed over the last REST_WINDOW_S, m/s."""
    t0 = time.perf_counter()
    execution = execution or ExecutionConfig(task=spec.task)
    width0 = 2 * panda.FINGER_MAX if initial_width is None else initial_width
    station_config = StationConfig(
        q0=list(q0),
        gripper_width0=width0,
        scene_cameras=[video_camera()] if video_path else [],
    )
    station = MakeStation(scene=scene, config=station_config)
    robot, model = MakeRobotDiagram(scene=None)
    executor = SkillExecutor(
        policy=policy,
        plant=robot.plant(),
        model=model,
        config=execution,
        initial_width=0.0 if spec.task == "place" else None,
    )
    bodies = station.scene_bodies
    allowed = {bodies.target}
    monitor = ContactMonitor(
        plant=station.plant,
        robot_instance=station.panda.instance,
        allowed_bodies=allowed,
        table_body=bodies.bodies["table"],
        fingers_may_touch_table=spec.task == "grasp",
    )
    diagram, recorder = MakeSkillDiagram(
        station=station,
        executor=executor,
        monitor=monitor,
        video_camera_name="video" if video_path else None,
    )
    context = diagram.CreateDefaultContext()
    station.start_episode(context, seed=spec.seed)
    executor_context = executor.GetMyMutableContextFromRoot(context)
    executor.initialize(executor_context, np.asarray(q0))
    plant_context = station.plant.GetMyContextFromRoot(context)
    body = station.plant.get_body(bodies.target)
    z0 = body.EvalPoseInWorld(plant_context).translation()[2]
    timings["build_s"] = time.perf_counter() - t0

    t1 = time.perf_counter()
    simulator = Simulator(diagram, context)
    limit = execution.settle_s + (execution.max_steps + 2) / execution.rate_hz
    limit += execution.duration_after_skill() + 0.5
    z_hold = []
    dt = 0.1
    while executor.phase(executor_context) != "done" and context.get_time() < limit:
        simulator.AdvanceTo(context.get_time() + dt)
        if executor.phase(executor_context) in ("hold", "done"):
            z_hold.append(body.EvalPoseInWorld(plant_context).translation()[2])
        if monitor.collision(monitor.GetMyContextFromRoot(context)):
            break
    if spec.task == "place" and not monitor.collision(
        monitor.GetMyContextFromRoot(context)
    ):
        # "Comes to rest": give a rocking or rolling object up to REST_WAIT_S more.
        # Rest is judged on the mean speed over a window: the instantaneous speed of
        # an object resting on many convex pieces jitters in the discrete contact.
        t_end = context.get_time() + REST_WAIT_S
        while True:
            p0 = body.EvalPoseInWorld(plant_context).translation()
            simulator.AdvanceTo(context.get_time() + REST_WINDOW_S)
            p1 = body.EvalPoseInWorld(plant_context).translation()
            rest_speed = float(np.linalg.norm(p1 - p0)) / REST_WINDOW_S
            if rest_speed < REST_SPEED or context.get_time() >= t_end:
                break
    timings["rollout_s"] = time.perf_counter() - t1
    timings["sim_s"] = context.get_time()

    collision = monitor.collision(monitor.GetMyContextFromRoot(context))
    end = executor.end_reason(executor_context)
    if collision:
        success, reason = False, f"collision: {collision}"
    elif end != "gripper":
        success, reason = False, end or "did not finish"
    elif spec.task == "grasp":
        success = grasp_succeeded(np.array(z_hold), z0)
        reason = "" if success else "object not held after the lift"
    else:
        success, reason = judge(station, plant_context, rest_speed)
    if recorder is not None and recorder.num_frames:
        recorder.save(video_path)
    log = executor.log
    n_points = max((len(s.target_cloud_E) for s in log), default=0)
    clouds = np.zeros((len(log), n_points, 3), np.float32)
    for i, s in enumerate(log):
        clouds[i, : len(s.target_cloud_E)] = s.target_cloud_E
    return EpisodeRecord(
        spec=spec,
        scene_yaml=sp.scene_to_yaml(scene),
        object_source=object_source,
        success=bool(success),
        collision=bool(collision),
        failure_reason=reason,
        target_cloud_E=clouds,
        target_raw_count=np.array([s.target_raw_count for s in log], np.int32),
        X_WE=np.array([s.X_WE for s in log]).reshape(-1, 4, 4),
        actions=np.array([s.action for s in log]).reshape(-1, 4, 4),
        gripper=np.array([s.gripper for s in log], np.uint8),
        q=np.array([s.q for s in log]).reshape(-1, 7),
        timings=timings,
    )


def target_mesh(obj: sp.SceneObject):
    """The object's mesh in its frame O (a trimesh), for grasp annotation: the
    library instance, the user's OBJ (scaled), or the primitive."""
    import trimesh

    shape = obj.shape
    if obj.source and obj.source.count("/") == 2:
        return lib.parse_source(obj.source).mesh()
    if isinstance(shape, sp.Mesh):
        mesh = trimesh.load(shape.path, force="mesh")
        return mesh.apply_scale(shape.scale)
    if isinstance(shape, sp.Box):
        return trimesh.creation.box(shape.size)
    if isinstance(shape, sp.Cylinder):
        return trimesh.creation.cylinder(radius=shape.radius, height=shape.length)
    return trimesh.creation.icosphere(subdivisions=3, radius=shape.radius)


def grasp_oracle_completes(
    scene: sp.SceneSpec, config: RolloutConfig | None = None
) -> bool:
    """True if the grasp oracle grasps and lifts the scene's target without any
    collision, from a start behind the pre-grasp of its preferred grasp, as in the
    demonstrations (start_pose.approach_start_pose). The scene generator's oracle
    hook (``generate_scene(oracle=grasp_oracle_completes)``): the oracle ignores
    obstacles, so a scene it completes is one a converged skill can.
    """
    if scene.task != "grasp":
        raise ValueError(
            f"grasp_oracle_completes needs a grasp scene, got {scene.task!r}"
        )
    config = config or RolloutConfig()
    rng = np.random.default_rng([scene.seed, 0x0AC1E])
    decomposition = DecompositionConfig()
    cache = decomposition.cache_root()
    mesh = target_mesh(scene.target)
    source = scene.target.source or f"mesh_{mesh_hash(mesh)[:16]}"
    grasps = load_or_sample_grasps(mesh=mesh, source=source, cache_root=cache)
    X_WO = scene.target.X_WO.GetDeterministicValue()
    # Validated in this very scene (clutter included), cached under its own key.
    scene_key = hashlib.sha256(sp.scene_to_yaml(scene).encode()).hexdigest()[:16]
    validity = GraspValidityCache(cache, f"{source}@scene_{scene_key}")
    candidates = world_grasps(grasps, X_WO)
    found = _grasp_and_start(rng, scene, candidates, grasps, mesh, validity, config)
    if found is not None:
        X_WG, q0 = found
        record = execute_skill_episode(
            spec=EpisodeSpec(task="grasp", index=0, seed=scene.seed),
            scene=scene,
            q0=q0,
            policy=WaypointOracle(grasp_waypoints(X_WG, PREGRASP), config.oracle),
            object_source=source,
            timings={},
        )
        return record.success and not record.collision
    return False
