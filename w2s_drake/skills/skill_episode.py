"""One skill episode: a policy run through the skill execution in the station from a
given start, judged as DESIGN §5 says. Shared by the oracles, the learnt skills and
the baselines.
"""

import time

import numpy as np
from pydrake.systems.analysis import Simulator

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.perception.wrist_perception import PerceptionConfig
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.pipeline_supervisor import HoldTrajectory, PipelineSupervisor
from w2s_drake.skills.skill_execution import (
    ExecutionConfig,
    SkillExecutor,
)
from w2s_drake.station.diagrams import MakeSkillDiagram
from w2s_drake.station.outcome import ContactMonitor, grasp_failed, grasp_succeeded
from w2s_drake.station.reach_camera import ReachFraming
from w2s_drake.station.station import (
    MakeRobotDiagram,
    MakeStation,
    SetPandaPositions,
    StationConfig,
    action_video_camera,
)

# An object slower than this is at rest, m/s; how long a placed object may take to
# come to rest after the retreat, s (objects rock in bowls and roll in trays).
REST_SPEED = 0.01
REST_WAIT_S = 5.0
REST_WINDOW_S = 0.2


def _action_point(scene: sp.SceneSpec) -> np.ndarray:
    """Where a skill episode's action is: the object grasped, or the container."""
    obj = scene.container if scene.task == "place" and scene.container else scene.target
    return np.asarray(obj.X_WO.GetDeterministicValue().translation())


class SkillEpisodeRunner:
    """A scene's station, skill executor and contact monitor, built once; each
    ``run`` starts a fresh context from a given start, so many starts in one scene
    (the affordance rollouts, an evaluation's methods) pay for one build.

    Args:
        scene: the scene (its target is the object grasped, or held when placing).
        policy: a SkillPolicy (oracle, learnt skill, baseline).
        task: "grasp" or "place".
        execution: the skill execution's timing (default: ExecutionConfig(task)).
        initial_width: the fingers' opening at the start, m (default fully open).
        judge: ``judge(station, plant_context, speed) -> (success, reason)`` decides
            a place episode; speed is the object's mean speed over the last
            REST_WINDOW_S, m/s.
        video: add the scene camera, so runs can be filmed.
        q_build: the arm's joint angles when the station is built and checked for
            interpenetration (default: the station's home configuration).
        reach: add a PipelineSupervisor, so each run may first follow a reach
            trajectory to its start (the deployed pipeline).
        scorer: with reach, an AffordanceScorer in the diagram: ``run`` then takes
            the scene observation it scores, and the record's timings carry its
            score of the configuration reached (``start_score``).
        video_side: where the video camera films from (station.action_video_camera:
            "front", or "robot" for scenes whose structure hides the front). With
            reach, the camera frames the hand and the target together during the
            reach and settles on the action after it (station/reach_camera.py).
        meshcat: a pydrake Meshcat: every episode ``run`` is drawn there and, when
            it ends, published as a recording the viewer can replay.
        decomposition: the coacd settings and cache of the scene's meshes (default
            DecompositionConfig()).
        stop_at_failure: stop an episode as soon as it has certainly failed: at
            its first collision (within the contact monitor's 10 ms), or (grasp)
            at the first height sampled over the hold below the success height
            (grasp_failed). The verdict is the one the whole episode would get,
            but for a collision that would have come after a failed hold; the
            record's steps and timings end there. False runs every episode to
            its end.
        plant: the station's MultibodyPlantConfig (time step, contact model;
            default StationConfig's): physics settings under measurement
            (scripts/tools/rollout_label_check.py).
        weld_obstacles: weld the scene's free obstacles at rest
            (StationConfig.weld_obstacles; the target, held object and container
            stay free): a physics setting under measurement, off by default.
        held_X_EO: place: the held object's pose in the TCP frame E (its grasp).
            Each run then starts with it in the hand at X_WE(q) @ X_EO, q the
            arm's configuration at the start (the reach's start with a reach),
            whatever pose the scene gives it, so one diagram serves every start
            of a scene; None: the object starts where the scene puts it.
    """

    def __init__(
        self,
        *,
        scene: sp.SceneSpec,
        policy,
        task: str,
        execution: ExecutionConfig | None = None,
        initial_width: float | None = None,
        judge=None,
        video: bool = False,
        q_build: np.ndarray | None = None,
        reach: bool = False,
        scorer=None,
        video_side: str = "front",
        meshcat=None,
        decomposition=None,
        stop_at_failure: bool = True,
        held_X_EO=None,
        plant=None,
        weld_obstacles: bool = False,
    ):
        t0 = time.perf_counter()
        self._held_X_EO = held_X_EO
        self.stop_at_failure = stop_at_failure
        if task == "place" and judge is None:
            raise ValueError("a place episode needs a judge of the placement")
        self.scene, self.task, self._judge = scene, task, judge
        self.execution = execution or ExecutionConfig(task=task)
        self._width0 = 2 * panda.FINGER_MAX if initial_width is None else initial_width
        # The video camera framed on the action; with a reach, a ReachCamera that
        # frames the hand and the target together until the reach ends.
        p_WAction = _action_point(scene)
        camera = action_video_camera(p_WAction, side=video_side) if video else None
        framing = None
        if camera is not None and reach:
            framing = ReachFraming(camera, tuple(p_WAction), video_side)
        station_config = StationConfig(
            **({} if q_build is None else {"q0": list(q_build)}),
            gripper_width0=self._width0,
            scene_cameras=[camera] if camera is not None and not reach else [],
            # The skill sees the target cloud only: no obstacle or table FPS.
            perception=PerceptionConfig(clouds=["target"]),
            **({} if plant is None else {"plant": plant}),
            weld_obstacles=weld_obstacles,
        )
        scene.require_target("a skill episode")
        self.station = MakeStation(
            scene=scene, config=station_config, decomposition=decomposition
        )
        robot, model = MakeRobotDiagram(scene=None)
        self.executor = SkillExecutor(
            policy=policy,
            plant=robot.plant(),
            model=model,
            config=self.execution,
            initial_width=0.0 if task == "place" else None,
        )
        bodies = self.station.scene_bodies
        self.monitor = ContactMonitor(
            plant=self.station.plant,
            robot_instance=self.station.panda.instance,
            allowed_bodies={bodies.target},
            table_body=bodies.bodies.get("table"),
            fingers_may_touch_table=task == "grasp",
            terminate=stop_at_failure,
        )
        self._scorer = scorer
        # A place reach carries the held object: the gripper stays commanded
        # closed (force-limited), as the place skill's executor starts it.
        reach_width = 0.0 if task == "place" else self._width0
        self.supervisor = PipelineSupervisor(reach_width=reach_width) if reach else None
        self.diagram, self._recorder = MakeSkillDiagram(
            station=self.station,
            executor=self.executor,
            monitor=self.monitor,
            supervisor=self.supervisor,
            scorer=scorer,
            video_camera_name="video" if video and not reach else None,
            reach_camera=framing,
            meshcat=meshcat,
        )
        self._reach_camera = (
            self.diagram.GetSubsystemByName("reach_camera") if framing else None
        )
        self._meshcat = (
            self.diagram.GetSubsystemByName("meshcat_visualizer") if meshcat else None
        )
        self._body = self.station.plant.get_body(bodies.target)
        self._scene_yaml = sp.scene_to_yaml(scene)
        self.final_memory = None
        self.build_s = time.perf_counter() - t0

    def _start(self, q0: np.ndarray, seed: int, reach):
        """A fresh context: the scene as specified, the arm at q0 (or at the reach's
        start, the skill to start from q0 when the reach ends), noise seeded."""
        station, plant = self.station, self.station.plant
        context = self.diagram.CreateDefaultContext()
        station.start_episode(context, seed=seed)
        handover = None
        q_initial = q0
        if self.supervisor is not None:
            reach = HoldTrajectory(q0) if reach is None else reach
            q_end = reach.value(reach.end_time()).ravel()
            if np.max(np.abs(q_end - q0)) > 1e-6:
                raise ValueError(
                    f"the reach ends at {np.round(q_end, 4).tolist()}, not at the "
                    f"skill's start {np.round(q0, 4).tolist()}"
                )
            handover = self.supervisor.set_reach(
                self.supervisor.GetMyMutableContextFromRoot(context), reach
            )
            if self._reach_camera is not None:
                self._reach_camera.set_reach_end(
                    self._reach_camera.GetMyMutableContextFromRoot(context), handover
                )
            q_initial = reach.value(0.0).ravel()
        elif reach is not None:
            raise ValueError("this runner was built without reach=True")
        plant_context = plant.GetMyMutableContextFromRoot(context)
        SetPandaPositions(
            plant=plant,
            plant_context=plant_context,
            model=station.panda,
            q=q_initial,
            gripper_width=self._width0,
        )
        if self._held_X_EO is not None:
            tcp = plant.GetFrameByName(station.panda.tcp_frame, station.panda.instance)
            plant.SetFreeBodyPose(
                plant_context,
                self._body,
                tcp.CalcPoseInWorld(plant_context) @ self._held_X_EO,
            )
        self.executor.initialize(
            self.executor.GetMyMutableContextFromRoot(context), q0, start_time=handover
        )
        return context, handover or 0.0

    def run(
        self,
        *,
        spec: EpisodeSpec,
        q0: np.ndarray,
        object_source: str,
        timings: dict[str, float] | None = None,
        video_path: str | None = None,
        reach=None,
        observation=None,
    ) -> EpisodeRecord:
        """Runs the policy from q0 (7 joint angles, rad) and judges the outcome.

        With ``reach`` (a runner built with reach=True), the arm starts at the
        reach trajectory's start and follows it to q0 (where it must end) before
        the skill runs; a collision during the reach fails the episode too.
        """
        if video_path and self._recorder is None:
            raise ValueError("this runner was built without video=True")
        timings = {} if timings is None else timings
        timings.setdefault("build_s", self.build_s)
        q0 = np.asarray(q0, dtype=float)
        context, handover = self._start(q0, spec.seed, reach)
        if self._scorer is not None:
            if observation is None:
                raise ValueError("a runner with a scorer needs the scene observation")
            self._scorer.GetInputPort("scene_observation").FixValue(
                self._scorer.GetMyMutableContextFromRoot(context), observation
            )
        if self._recorder is not None:
            self._recorder.clear()
        execution, executor, monitor = self.execution, self.executor, self.monitor
        executor_context = executor.GetMyMutableContextFromRoot(context)
        monitor_context = monitor.GetMyContextFromRoot(context)
        plant_context = self.station.plant.GetMyContextFromRoot(context)
        body = self._body
        z0 = body.EvalPoseInWorld(plant_context).translation()[2]

        t1 = time.perf_counter()
        simulator = Simulator(self.diagram, context)
        if self._meshcat is not None:
            self._meshcat.DeleteRecording()
            self._meshcat.StartRecording()
        limit = handover + execution.settle_s
        limit += (execution.max_steps + 2) / execution.rate_hz
        limit += execution.duration_after_skill() + 0.5
        z_hold = []
        dt = 0.1
        while executor.phase(executor_context) != "done" and context.get_time() < limit:
            simulator.AdvanceTo(context.get_time() + dt)
            if executor.phase(executor_context) in ("hold", "done"):
                z_hold.append(body.EvalPoseInWorld(plant_context).translation()[2])
            # The episode has failed: no need to simulate the rest.
            if self.stop_at_failure and (
                monitor.collision(monitor_context)
                or (self.task == "grasp" and grasp_failed(z_hold, z0))
            ):
                break
        rest_speed = np.inf
        if self.task == "place" and not monitor.collision(monitor_context):
            # "Comes to rest": give a rocking or rolling object up to REST_WAIT_S more.
            # Rest is judged on the mean speed over a window: the instantaneous speed
            # of an object resting on many convex pieces jitters in discrete contact.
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
        if self._meshcat is not None:
            self._meshcat.StopRecording()
            self._meshcat.PublishRecording()
        # The policy's memory at the end (a sink, like the executor's log): where
        # a two-stage policy handed over, say.
        self.final_memory = executor.memory(executor_context)
        if self._scorer is not None:
            timings["start_score"] = self.supervisor.start_score(
                self.supervisor.GetMyContextFromRoot(context)
            )

        collision = monitor.collision(monitor_context)
        end = executor.end_reason(executor_context)
        if collision:
            success, reason = False, f"collision: {collision}"
        elif end != "gripper":
            success, reason = False, end or "did not finish"
        elif self.task == "grasp":
            success = grasp_succeeded(np.array(z_hold), z0)
            reason = "" if success else "object not held after the lift"
        else:
            success, reason = self._judge(self.station, plant_context, rest_speed)
        if video_path and self._recorder.num_frames:
            self._recorder.save(video_path)
        return _record(
            spec,
            self._scene_yaml,
            object_source,
            executor.log,
            timings,
            success=bool(success),
            collision=bool(collision),
            reason=reason,
        )


def _record(
    spec, scene_yaml, object_source, log, timings, *, success, collision, reason
) -> EpisodeRecord:
    """The episode's record from the executor's step log."""
    n_points = max((len(s.target_cloud_E) for s in log), default=0)
    clouds = np.zeros((len(log), n_points, 3), np.float32)
    for i, s in enumerate(log):
        clouds[i, : len(s.target_cloud_E)] = s.target_cloud_E
    return EpisodeRecord(
        spec=spec,
        scene_yaml=scene_yaml,
        object_source=object_source,
        success=success,
        collision=collision,
        failure_reason=reason,
        target_cloud_E=clouds,
        target_raw_count=np.array([s.target_raw_count for s in log], np.int32),
        X_WE=np.array([s.X_WE for s in log]).reshape(-1, 4, 4),
        actions=np.array([s.action for s in log]).reshape(-1, 4, 4),
        gripper=np.array([s.gripper for s in log], np.uint8),
        q=np.array([s.q for s in log]).reshape(-1, 7),
        timings=timings,
    )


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
    decomposition=None,
) -> EpisodeRecord:
    """Runs ``policy`` through the skill execution in the station from q0 and judges
    the outcome: one SkillEpisodeRunner, one run (its arguments say what each is)."""
    runner = SkillEpisodeRunner(
        decomposition=decomposition,
        scene=scene,
        policy=policy,
        task=spec.task,
        execution=execution or ExecutionConfig(task=spec.task),
        initial_width=initial_width,
        judge=judge,
        video=bool(video_path),
        q_build=q0,
    )
    return runner.run(
        spec=spec,
        q0=q0,
        object_source=object_source,
        timings=timings,
        video_path=video_path,
    )
