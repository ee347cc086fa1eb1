"""The diagrams that drive the station: a joint trajectory, or a skill's SkillExecutor
(skills/skill_execution.py) with a ContactMonitor and an optional video recorder, and,
for the deployed pipeline, a PipelineSupervisor that runs the reach to the chosen
start before the skill (w2s_drake/pipeline/ observes the scene and chooses the
start; the diagram is wired here).
"""

from __future__ import annotations

from pydrake.geometry import MeshcatVisualizer
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Demultiplexer,
    TrajectorySource,
)
from pydrake.trajectories import Trajectory

from w2s_drake.station.reach_camera import AddReachCamera, ReachFraming
from w2s_drake.station.station import Station
from w2s_drake.station.video import VideoRecorder


def MakeTrajectoryFollowingDiagram(
    *,
    station: Station,
    q_traj: Trajectory,
    width_traj: Trajectory,
    video_camera_name: str | None = None,
) -> tuple[Diagram, VideoRecorder | None]:
    """The station driven by a joint trajectory (7 arm joints, rad) and a gripper
    width trajectory (m), optionally recording a scene camera.

    The joint velocity command is the trajectory's derivative.
    """
    if q_traj.rows() != 7 or width_traj.rows() != 1:
        raise ValueError(
            f"q_traj must have 7 rows and width_traj 1, got {q_traj.rows()}"
            f" and {width_traj.rows()}"
        )
    builder = DiagramBuilder()
    plant_station = builder.AddNamedSystem("station", station.diagram)
    q_source = builder.AddNamedSystem(
        "q_trajectory", TrajectorySource(q_traj, output_derivative_order=1)
    )
    split = builder.AddNamedSystem("q_v_split", Demultiplexer([7, 7]))
    builder.Connect(q_source.get_output_port(), split.get_input_port())
    builder.Connect(
        split.get_output_port(0), plant_station.GetInputPort("panda_q_desired")
    )
    builder.Connect(
        split.get_output_port(1), plant_station.GetInputPort("panda_v_desired")
    )
    width_source = builder.AddNamedSystem(
        "width_trajectory", TrajectorySource(width_traj)
    )
    builder.Connect(
        width_source.get_output_port(),
        plant_station.GetInputPort("gripper_width_desired"),
    )
    recorder = _add_recorder(builder, station, plant_station, video_camera_name)
    return builder.Build(), recorder


def MakeSkillDiagram(
    *,
    station: Station,
    executor,
    monitor=None,
    supervisor=None,
    scorer=None,
    video_camera_name: str | None = None,
    reach_camera: ReachFraming | None = None,
    meshcat=None,
) -> tuple[Diagram, VideoRecorder | None]:
    """The station driven by a SkillExecutor (skills/skill_execution.py), with an
    optional ContactMonitor (station/outcome.py) and video recorder.

    The recorder films the station's scene camera ``video_camera_name``, or, with
    ``reach_camera``, a ReachCamera named "reach_camera" (station/reach_camera.py)
    that follows the hand during the supervisor's reach.

    With a ``meshcat`` (pydrake.geometry.Meshcat) the station's illustration
    geometry is drawn there by a MeshcatVisualizer named "meshcat_visualizer"
    (its recording is what the runner publishes for replay).

    With a PipelineSupervisor (skills/pipeline_supervisor.py) the executor's
    commands go through it: it drives the station along the reach to the start,
    then passes the skill's commands on (the deployed pipeline's diagram). A
    scorer (the AffordanceScorer, affordance/scorer.py) scores the measured arm
    configuration; the supervisor keeps its score at the hand-over.
    """
    builder = DiagramBuilder()
    plant_station = builder.AddNamedSystem("station", station.diagram)
    builder.AddNamedSystem("skill_executor", executor)
    builder.Connect(
        plant_station.GetOutputPort("panda_state"), executor.GetInputPort("panda_state")
    )
    builder.Connect(
        plant_station.GetOutputPort("segmented_clouds"),
        executor.GetInputPort("segmented_clouds"),
    )
    builder.Connect(
        plant_station.GetOutputPort("gripper_width"),
        executor.GetInputPort("gripper_width"),
    )
    commands = ("panda_q_desired", "panda_v_desired", "gripper_width_desired")
    if scorer is not None and supervisor is None:
        raise ValueError("a scorer needs the supervisor (it scores the hand-over)")
    if supervisor is None:
        for port in commands:
            builder.Connect(
                executor.GetOutputPort(port), plant_station.GetInputPort(port)
            )
    else:
        builder.AddNamedSystem("pipeline_supervisor", supervisor)
        for port, skill_port in zip(
            commands,
            ("skill_q_desired", "skill_v_desired", "skill_width_desired"),
            strict=True,
        ):
            builder.Connect(
                executor.GetOutputPort(port), supervisor.GetInputPort(skill_port)
            )
            builder.Connect(
                supervisor.GetOutputPort(port), plant_station.GetInputPort(port)
            )
        if scorer is not None:
            builder.AddNamedSystem("affordance_scorer", scorer)
            state = builder.AddNamedSystem("panda_state_split", Demultiplexer([7, 7]))
            builder.Connect(
                plant_station.GetOutputPort("panda_state"), state.get_input_port()
            )
            builder.Connect(state.get_output_port(0), scorer.GetInputPort("panda_q"))
            builder.Connect(
                scorer.GetOutputPort("score"), supervisor.GetInputPort("start_score")
            )
    if monitor is not None:
        builder.AddNamedSystem("contact_monitor", monitor)
        builder.Connect(
            plant_station.GetOutputPort("contact_results"),
            monitor.GetInputPort("contact_results"),
        )
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, plant_station.GetOutputPort("query_object"), meshcat
        )
        visualizer.set_name("meshcat_visualizer")
    if reach_camera is not None:
        camera = AddReachCamera(builder=builder, station=station, framing=reach_camera)
        builder.Connect(
            plant_station.GetOutputPort("query_object"),
            camera.GetInputPort("query_object"),
        )
        recorder = builder.AddNamedSystem(
            "video_recorder",
            VideoRecorder(
                width=reach_camera.camera.width,
                height=reach_camera.camera.height,
                fps=reach_camera.camera.fps,
            ),
        )
        builder.Connect(
            camera.GetOutputPort("rgb_image"), recorder.GetInputPort("rgb_image")
        )
    else:
        recorder = _add_recorder(builder, station, plant_station, video_camera_name)
    return builder.Build(), recorder


def _add_recorder(builder, station, plant_station, video_camera_name):
    if video_camera_name is None:
        return None
    camera = next(
        (c for c in station.config.scene_cameras if c.name == video_camera_name), None
    )
    if camera is None:
        raise ValueError(f"the station has no scene camera {video_camera_name!r}")
    recorder = builder.AddNamedSystem(
        "video_recorder",
        VideoRecorder(width=camera.width, height=camera.height, fps=camera.fps),
    )
    builder.Connect(
        plant_station.GetOutputPort(f"{video_camera_name}_rgb_image"),
        recorder.GetInputPort("rgb_image"),
    )
    return recorder
