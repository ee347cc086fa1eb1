"""One skill episode: a policy run through the skill execution in the station from a
given start, judged as DESIGN §5 says. Shared by the oracles, the learnt skills and
the baselines.
"""

import time

import numpy as np
from pydrake.systems.analysis import Simulator

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.skill_execution import (
    ExecutionConfig,
    SkillExecutor,
)
from w2s_drake.station.diagrams import MakeSkillDiagram
from w2s_drake.station.outcome import ContactMonitor, grasp_succeeded
from w2s_drake.station.station import (
    MakeRobotDiagram,
    MakeStation,
    StationConfig,
    video_camera,
)

# An object slower than this is at rest, m/s; how long a placed object may take to
# come to rest after the retreat, s (objects rock in bowls and roll in trays).
REST_SPEED = 0.01


REST_WAIT_S = 5.0


REST_WINDOW_S = 0.2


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
    scene.require_target("a skill episode")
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
        table_body=bodies.bodies.get("table"),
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
