"""The station: the robot, the scene and the sensors in one Drake diagram.

The station is a MultibodyPlant (SAP discrete contact) with the Panda on the table and
the scene's objects, joint-level PD control of the arm and a force-limited gripper
(the plant's own PD-controlled actuators, solved implicitly by SAP; the arm's gravity
is compensated, as Franka's controller does), the wrist RGB-D camera with the
perception that turns its images into segmented clouds, and optional fixed scene
cameras for videos.

Station ports (names carry frames and units):

- inputs: ``panda_q_desired`` (7, rad), ``panda_v_desired`` (7, rad/s),
  ``gripper_width_desired`` (1, m; 0 closes with the force limit, 0.08 opens).
- outputs: ``panda_state`` (14: q, v of the arm), ``gripper_width`` (1, m),
  ``plant_state``, ``body_poses``, ``query_object``, ``contact_results``,
  ``wrist_depth_image``, ``wrist_label_image``, ``segmented_clouds``, and
  ``<name>_rgb_image`` for each scene camera.
"""

import copy
import dataclasses as dc

import numpy as np
from pydrake.common.schema import Transform
from pydrake.geometry import (
    MakeRenderEngineVtk,
    Rgba,
    SceneGraph,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    DiscreteContactApproximation,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import PdControllerGains
from pydrake.planning import RobotDiagram, RobotDiagramBuilder
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    Gain,
    MatrixGain,
    Multiplexer,
)
from pydrake.systems.sensors import CameraConfig, RgbdSensor

from w2s_drake.perception.point_cloud import CameraIntrinsics
from w2s_drake.perception.wrist_perception import PerceptionConfig, WristPerception
from w2s_drake.robot import panda
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.scenes.render import render_engine_params
from w2s_drake.scenes.scene_models import (
    AddScene,
    SceneBodies,
    check_no_interpenetration,
)
from w2s_drake.scenes.spec import SceneSpec
from w2s_drake.station.welded_obstacles import with_obstacles_welded

RENDERER = "vtk"


def _wrist_camera() -> CameraConfig:
    # A depth camera like a RealSense D435 at 160x120: 58 degrees vertical view,
    # depth from 7 cm to 2 m.
    return CameraConfig(
        name="wrist",
        width=160,
        height=120,
        focal=CameraConfig.FovDegrees(y=58.0),
        clipping_near=0.01,
        clipping_far=3.0,
        z_near=0.07,
        z_far=2.0,
        fps=30.0,
        renderer_name=RENDERER,
        rgb=False,
        depth=True,
        label=True,
    )


def look_at(p_WC: np.ndarray, p_WT: np.ndarray) -> RigidTransform:
    """Pose X_WC of a camera at p_WC looking at p_WT (camera +z forward, +y down),
    with the world's +z up in the image."""
    p_WC, p_WT = np.asarray(p_WC, float), np.asarray(p_WT, float)
    z = p_WT - p_WC
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    if np.linalg.norm(x) < 1e-9:
        raise ValueError("look_at: the view direction is vertical; pick another p_WC")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), p_WC)


def video_camera(
    name: str = "video",
    *,
    p_WC: tuple[float, float, float] = (1.45, -0.95, 1.0),
    p_WT: tuple[float, float, float] = (0.35, 0.0, 0.35),
    width: int = 640,
    height: int = 480,
) -> CameraConfig:
    """A fixed scene camera (RGB only) at p_WC looking at p_WT, for videos."""
    X_WC = look_at(np.array(p_WC), np.array(p_WT))
    return CameraConfig(
        name=name,
        width=width,
        height=height,
        focal=CameraConfig.FovDegrees(y=45.0),
        X_PB=Transform(X_WC),
        fps=30.0,
        renderer_name=RENDERER,
        rgb=True,
        depth=False,
        label=False,
        background=Rgba(0.92, 0.94, 0.97, 1.0),
    )


def action_video_camera(
    p_WTarget,
    *,
    name: str = "video",
    distance: float = 0.55,
    side: str = "front",
    **kw,
) -> CameraConfig:
    """A scene camera framed on the action around a target at p_WTarget: from the
    front and the robot's right of the target, 25 degrees up, ``distance`` m away,
    aimed 15 cm above it (the hand 30 cm above the target and 15 cm to any side,
    and the lift, stay in the frame); at 45 degrees of vertical field of view a
    10 cm object fills about a sixth of the frame's height (an eighth from the
    robot's side; a tenth from 1 m, the earlier default).

    ``side="robot"`` films from the robot's side of the target instead (70 degrees
    to its right, 40 degrees up): walls, shelves and cubbies open towards the robot,
    so their back and sides do not hide the hand."""
    p_WT, direction = action_view(p_WTarget, side=side)
    return video_camera(
        name, p_WC=tuple(p_WT + distance * direction), p_WT=tuple(p_WT), **kw
    )


def action_view(p_WTarget, *, side: str = "front") -> tuple[np.ndarray, np.ndarray]:
    """(p_WAim, u_W) of action_video_camera: the point it aims at (15 cm above the
    target) and the unit direction from there to the camera."""
    if side not in ("front", "robot"):
        raise ValueError(f"action_video_camera: side {side!r} not 'front' or 'robot'")
    p_WT = np.asarray(p_WTarget, float) + [0.0, 0.0, 0.15]
    bearing = np.arctan2(p_WT[1], p_WT[0])
    azimuth, elevation = bearing - np.deg2rad(50.0), np.deg2rad(25.0)
    if side == "robot":
        azimuth, elevation = bearing + np.pi - np.deg2rad(70.0), np.deg2rad(40.0)
    direction = np.array(
        [
            np.cos(elevation) * np.cos(azimuth),
            np.cos(elevation) * np.sin(azimuth),
            np.sin(elevation),
        ]
    )
    return p_WT, direction


@dc.dataclass
class StationConfig:
    """Everything about the station but the scene."""

    # Plant time step and contact model (SAP is required by the coupled fingers).
    # 2 ms: SAP is stable there and grasps hold as at 1 ms (the station demo lifts the
    # box by the same 14.7 cm), at twice the speed; see README's benchmark table.
    plant: MultibodyPlantConfig = dc.field(
        default_factory=lambda: MultibodyPlantConfig(
            time_step=2e-3, discrete_contact_approximation="sap"
        )
    )
    # Joint PD gains of the arm, N m / rad and N m s / rad.
    arm_kp: list[float] = dc.field(
        default_factory=lambda: [1500.0, 1500.0, 1500.0, 1500.0, 600.0, 600.0, 300.0]
    )
    arm_kd: list[float] = dc.field(
        default_factory=lambda: [80.0, 80.0, 80.0, 80.0, 25.0, 25.0, 12.0]
    )
    # Finger PD gains (N/m, N s/m) and the grip force limit (N): the Franka Hand's
    # continuous grasp force.
    gripper_kp: float = 2000.0
    gripper_kd: float = 30.0
    gripper_force_limit: float = 70.0
    # Initial arm configuration (rad) and gripper opening (m).
    q0: list[float] = dc.field(default_factory=lambda: list(panda.Q_HOME))
    gripper_width0: float = 2 * panda.FINGER_MAX
    # The wrist depth + label camera, mounted on panda_wrist_camera.
    wrist_camera: CameraConfig = dc.field(default_factory=_wrist_camera)
    # Fixed RGB cameras for videos (world frame poses).
    scene_cameras: list[CameraConfig] = dc.field(default_factory=list)
    perception: PerceptionConfig = dc.field(default_factory=PerceptionConfig)
    # Reject scenes whose objects start interpenetrating each other, the table or the
    # robot by more than this (m).
    interpenetration_tolerance: float = 2e-3
    # Weld the scene's free obstacles where the station's physics rests them
    # (station/welded_obstacles.py): a cheaper plant for skill episodes, which end
    # at the robot's first obstacle contact; the target and the container stay free.
    # Opt-in: docs/affordance.md, "Rollout speed", has its label check.
    weld_obstacles: bool = False

    def __post_init__(self):
        for name in ("arm_kp", "arm_kd", "q0"):
            if len(getattr(self, name)) != 7:
                raise ValueError(f"StationConfig.{name} needs 7 values")
        q0 = np.asarray(self.q0)
        if np.any(q0 < panda.Q_LOWER) or np.any(q0 > panda.Q_UPPER):
            raise ValueError(f"StationConfig.q0 {self.q0} is outside the joint limits")
        if not 0 <= self.gripper_width0 <= 2 * panda.FINGER_MAX:
            raise ValueError(f"gripper_width0 {self.gripper_width0} not in [0, 0.08]")
        if self.gripper_force_limit <= 0:
            raise ValueError(
                f"gripper_force_limit must be > 0: {self.gripper_force_limit}"
            )


@dc.dataclass
class Station:
    """The built station and handles into it."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    panda: panda.PandaModel
    scene_bodies: SceneBodies
    perception: WristPerception
    wrist_sensor: RgbdSensor
    # The scene the plant holds (with config.weld_obstacles: its obstacles fixed).
    scene: SceneSpec
    config: StationConfig

    def start_episode(self, root_context, *, seed: int) -> None:
        """The default state (below) and the perception noise seed of an episode."""
        self.set_default_state(root_context)
        self.perception.set_seed(
            self.perception.GetMyMutableContextFromRoot(root_context), seed
        )

    def set_default_state(self, root_context) -> None:
        """Arm at config.q0, gripper at config.gripper_width0, objects as specified."""
        plant_context = self.plant.GetMyMutableContextFromRoot(root_context)
        SetPandaPositions(
            plant=self.plant,
            plant_context=plant_context,
            model=self.panda,
            q=np.asarray(self.config.q0),
            gripper_width=self.config.gripper_width0,
        )


def SetPandaPositions(
    *,
    plant,
    plant_context,
    model: panda.PandaModel,
    q: np.ndarray,
    gripper_width: float,
) -> None:
    """Sets the 7 arm joints (rad) and both fingers (width / 2 each, m)."""
    q = np.asarray(q, dtype=float)
    if q.shape != (7,):
        raise ValueError(f"q must have 7 joint angles, got shape {q.shape}")
    for name, value in zip(panda.ARM_JOINTS, q, strict=True):
        plant.GetJointByName(name, model.instance).set_angle(plant_context, value)
    for name in panda.FINGER_JOINTS:
        joint = plant.GetJointByName(name, model.instance)
        joint.set_translation(plant_context, gripper_width / 2)


def _instance_q_index(plant: MultibodyPlant, model: panda.PandaModel, name: str) -> int:
    """Index of a Panda joint's position within the model instance's q vector."""
    starts = sorted(
        plant.GetJointByName(n, model.instance).position_start()
        for n in (*panda.ARM_JOINTS, *panda.FINGER_JOINTS)
    )
    return starts.index(plant.GetJointByName(name, model.instance).position_start())


def _add_robot_and_scene(
    *,
    plant: MultibodyPlant,
    scene: SceneSpec | None,
    decomposition: DecompositionConfig | None,
):
    model = panda.AddPanda(plant=plant)
    scene_bodies = (
        AddScene(scene=scene, plant=plant, decomposition=decomposition)
        if scene is not None
        else None
    )
    return model, scene_bodies


def MakeRobotDiagram(
    *,
    scene: SceneSpec | None,
    time_step: float = 1e-3,
    static_objects: bool = False,
    decomposition: DecompositionConfig | None = None,
) -> tuple[RobotDiagram, panda.PandaModel]:
    """A finalised RobotDiagram (plant + scene graph) of the Panda in a scene.

    For collision checking, IK and planning; no controllers, no cameras. With
    ``static_objects`` every object is welded where the scene puts it, so the only
    degrees of freedom are the Panda's and object-object / object-table contacts are
    filtered (as for any bodies welded to the world). ``decomposition``: the coacd
    settings and cache of the scene's meshes (default DecompositionConfig()).
    """
    if scene is not None and static_objects:
        scene = copy.deepcopy(scene)
        for obj in scene.all_objects():
            obj.fixed = True
    builder = RobotDiagramBuilder(time_step=time_step)
    plant = builder.plant()
    if time_step > 0:
        # SAP, as in the station, so the fingers' coupler constraint is parsed.
        plant.set_discrete_contact_approximation(DiscreteContactApproximation.kSap)
    model, _ = _add_robot_and_scene(
        plant=plant, scene=scene, decomposition=decomposition
    )
    plant.Finalize()
    return builder.Build(), model


def _set_panda_gains(plant: MultibodyPlant, model, config: StationConfig) -> None:
    for i, joint in enumerate(panda.ARM_JOINTS):
        actuator = plant.GetJointActuatorByName(f"{joint}_motor", model.instance)
        actuator.set_controller_gains(
            PdControllerGains(p=config.arm_kp[i], d=config.arm_kd[i])
        )
    finger = plant.GetJointActuatorByName("panda_finger_joint1_motor", model.instance)
    finger.set_controller_gains(
        PdControllerGains(p=config.gripper_kp, d=config.gripper_kd)
    )
    finger.set_effort_limit(config.gripper_force_limit)


def perception_label_roles(scene: SceneSpec, bodies: SceneBodies) -> dict[int, str]:
    """Render label -> perception role ("target", "obstacle", "table").

    The skill's target is the object to grasp, or the container when placing (the
    held object is then left out of every cloud).
    """
    if scene.task == "place":
        target_name = scene.container.name
    else:
        target_name = None if scene.target is None else scene.target.name
    roles = {}
    for name, body in bodies.bodies.items():
        if name == "table":
            roles[int(body)] = "table"
        elif name == target_name:
            roles[int(body)] = "target"
        elif scene.task == "place" and name == scene.target.name:  # Held.
            continue
        else:
            roles[int(body)] = "obstacle"
    return roles


def _add_camera(*, builder, plant, scene_graph, config: CameraConfig, parent_frame):
    color, depth = config.MakeCameras()
    body = parent_frame.body()
    X_PB = parent_frame.GetFixedPoseInBodyFrame()
    if parent_frame.index() == plant.world_frame().index():
        X_PB = config.X_PB.GetDeterministicValue()
    sensor = builder.AddNamedSystem(
        f"{config.name}_camera",
        RgbdSensor(
            parent_id=plant.GetBodyFrameIdOrThrow(body.index()),
            X_PB=X_PB,
            color_camera=color,
            depth_camera=depth,
        ),
    )
    builder.Connect(
        scene_graph.get_query_output_port(), sensor.query_object_input_port()
    )
    return sensor, X_PB


def MakeStation(
    *,
    scene: SceneSpec,
    config: StationConfig | None = None,
    decomposition: DecompositionConfig | None = None,
) -> Station:
    """Builds the station diagram for a scene (see the module docstring for ports);
    ``decomposition``: the coacd settings and cache of the scene's meshes (default
    DecompositionConfig()).

    Raises:
        SceneSpecError: the scene is invalid, or objects start interpenetrating each
            other, the table or the robot.
    """
    config = config or StationConfig()
    if config.weld_obstacles:
        scene = with_obstacles_welded(scene, config.plant, decomposition=decomposition)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(config.plant, builder)

    # The robot and the scene; the arm's gravity is compensated as on the real robot.
    model, bodies = _add_robot_and_scene(
        plant=plant, scene=scene, decomposition=decomposition
    )
    plant.set_gravity_enabled(model.instance, False)
    _set_panda_gains(plant, model, config)
    plant.Finalize()
    scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(render_engine_params()))

    # Commands: desired state of the 8 actuated joints, [q_arm, q_finger, v_arm, v_f].
    half = builder.AddNamedSystem("finger_from_width", Gain(0.5, 1))
    zero = builder.AddNamedSystem("finger_v_desired", ConstantVectorSource([0.0]))
    mux = builder.AddNamedSystem("panda_desired_state", Multiplexer([7, 1, 7, 1]))
    builder.Connect(half.get_output_port(), mux.get_input_port(1))
    builder.Connect(zero.get_output_port(), mux.get_input_port(3))
    builder.Connect(
        mux.get_output_port(), plant.get_desired_state_input_port(model.instance)
    )
    builder.ExportInput(mux.get_input_port(0), "panda_q_desired")
    builder.ExportInput(mux.get_input_port(2), "panda_v_desired")
    builder.ExportInput(half.get_input_port(), "gripper_width_desired")

    # Measurements: arm state (14) and gripper width (1) from the instance state (18).
    arm = np.array([_instance_q_index(plant, model, n) for n in panda.ARM_JOINTS])
    fingers = [_instance_q_index(plant, model, n) for n in panda.FINGER_JOINTS]
    nq = plant.num_positions(model.instance)
    select = np.zeros((14, 2 * nq))
    select[np.arange(7), arm] = 1.0
    select[7 + np.arange(7), nq + arm] = 1.0
    width = np.zeros((1, 2 * nq))
    width[0, fingers] = 1.0
    state = plant.get_state_output_port(model.instance)
    for name, D in (("panda_state", select), ("gripper_width", width)):
        gain = builder.AddNamedSystem(name, MatrixGain(D))
        builder.Connect(state, gain.get_input_port())
        builder.ExportOutput(gain.get_output_port(), name)
    builder.ExportOutput(plant.get_state_output_port(), "plant_state")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")

    # The wrist camera and its perception.
    camera_frame = plant.GetFrameByName(model.camera_frame, model.instance)
    wrist, X_BC = _add_camera(
        builder=builder,
        plant=plant,
        scene_graph=scene_graph,
        config=config.wrist_camera,
        parent_frame=camera_frame,
    )
    builder.ExportOutput(wrist.depth_image_32F_output_port(), "wrist_depth_image")
    builder.ExportOutput(wrist.label_image_output_port(), "wrist_label_image")
    tcp = plant.GetFrameByName(model.tcp_frame, model.instance)
    _, depth_camera = config.wrist_camera.MakeCameras()
    perception = builder.AddNamedSystem(
        "wrist_perception",
        WristPerception(
            intrinsics=CameraIntrinsics.from_camera_info(
                depth_camera.core().intrinsics()
            ),
            label_roles=perception_label_roles(scene, bodies),
            camera_body_index=camera_frame.body().index(),
            X_BC=X_BC,
            ee_body_index=tcp.body().index(),
            X_BE=tcp.GetFixedPoseInBodyFrame(),
            config=config.perception,
            rate_hz=config.wrist_camera.fps,
        ),
    )
    builder.Connect(
        wrist.depth_image_32F_output_port(), perception.GetInputPort("depth_image")
    )
    builder.Connect(
        wrist.label_image_output_port(), perception.GetInputPort("label_image")
    )
    builder.Connect(
        plant.get_body_poses_output_port(), perception.GetInputPort("body_poses")
    )
    builder.ExportOutput(
        perception.GetOutputPort("segmented_clouds"), "segmented_clouds"
    )

    # Fixed scene cameras for videos.
    for camera in config.scene_cameras:
        sensor, _ = _add_camera(
            builder=builder,
            plant=plant,
            scene_graph=scene_graph,
            config=camera,
            parent_frame=plant.world_frame(),
        )
        builder.ExportOutput(
            sensor.color_image_output_port(), f"{camera.name}_rgb_image"
        )

    diagram = builder.Build()
    station = Station(
        diagram=diagram,
        plant=plant,
        scene_graph=scene_graph,
        panda=model,
        scene_bodies=bodies,
        perception=perception,
        wrist_sensor=wrist,
        scene=scene,
        config=config,
    )
    # Reject impossible starts (objects inside each other, the table or the robot).
    context = diagram.CreateDefaultContext()
    station.set_default_state(context)
    check_no_interpenetration(
        plant,
        plant.GetMyContextFromRoot(context),
        tolerance=config.interpenetration_tolerance,
    )
    return station
