"""The station demo: the arm reaches a box, closes the gripper on it and lifts it.

A scripted, privileged-information motion (IK keyframes on the object's true pose,
joint-space cubic interpolation), to show the station end to end: physics, control,
gripper force limit, wrist perception and an offscreen video. The learnt pipeline
replaces it in ``w2s run`` once the skills exist.
"""

import dataclasses as dc
import time
from pathlib import Path

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.trajectories import PiecewisePolynomial

from w2s_drake.robot import panda
from w2s_drake.robot.inverse_kinematics import solve_tcp_ik
from w2s_drake.scenes import spec as sp
from w2s_drake.station.diagrams import MakeTrajectoryFollowingDiagram
from w2s_drake.station.station import (
    MakeRobotDiagram,
    MakeStation,
    StationConfig,
    video_camera,
)


@dc.dataclass
class StationDemoConfig:
    """The demo's scene and motion."""

    # Box to pick: size (m), position of its centre on the table (m), yaw (deg).
    box_size: list[float] = dc.field(default_factory=lambda: [0.05, 0.05, 0.10])
    box_xy: list[float] = dc.field(default_factory=lambda: [0.55, 0.05])
    box_yaw_deg: float = 25.0
    box_mass: float = 0.15
    # TCP height above the box centre at pre-grasp, and the lift height, m.
    pregrasp_height: float = 0.15
    lift_height: float = 0.15
    # Durations of reach, descend, close, lift, hold, s.
    durations: list[float] = dc.field(default_factory=lambda: [2.0, 1.5, 0.8, 1.5, 1.0])
    seed: int = 0

    def __post_init__(self):
        if len(self.box_size) != 3 or min(self.box_size) <= 0:
            raise ValueError(f"box_size needs 3 positive values, got {self.box_size}")
        if min(self.box_size[:2]) > 2 * panda.FINGER_MAX - 0.01:
            raise ValueError(f"box_size {self.box_size}: too wide for the gripper")
        if len(self.durations) != 5 or min(self.durations) <= 0:
            raise ValueError(f"durations needs 5 positive values, got {self.durations}")


@dc.dataclass
class StationDemoResult:
    success: bool
    lift_m: float
    sim_time_s: float
    wall_time_s: float
    real_time_factor: float
    target_points_seen_at_start: int
    video: str | None
    seed: int
    failure_reason: str = ""


def demo_scene(config: StationDemoConfig) -> sp.SceneSpec:
    """An open tabletop with the box and two obstacles out of the way."""
    sx, sy, sz = config.box_size
    target = sp.SceneObject(
        name="target",
        shape=sp.Box(size=list(config.box_size)),
        X_WO=Transform(
            RigidTransform(
                RollPitchYaw(0, 0, np.deg2rad(config.box_yaw_deg)),
                [*config.box_xy, sz / 2],
            )
        ),
        mass=config.box_mass,
        rgba=[0.2, 0.75, 0.25, 1.0],
    )
    obstacles = [
        sp.SceneObject(
            name="can",
            shape=sp.Cylinder(radius=0.035, length=0.12),
            X_WO=Transform(RigidTransform([0.45, -0.25, 0.06])),
            mass=0.2,
            rgba=[0.15, 0.15, 0.17, 1.0],
        ),
        sp.SceneObject(
            name="ball",
            shape=sp.Sphere(radius=0.04),
            X_WO=Transform(RigidTransform([0.7, 0.3, 0.04])),
            mass=0.1,
            rgba=[0.15, 0.15, 0.17, 1.0],
        ),
    ]
    return sp.SceneSpec(
        env_type=0, seed=config.seed, target=target, obstacles=obstacles
    )


def grasp_keyframes(scene: sp.SceneSpec, config: StationDemoConfig) -> list[np.ndarray]:
    """Arm configurations: home, pre-grasp, grasp, lift (IK on the true box pose)."""
    robot, model = MakeRobotDiagram(scene=scene)
    X_WO = scene.target.X_WO.GetDeterministicValue()
    # TCP above the box centre, pointing down, fingers closing across the box's x.
    x_O = X_WO.rotation().col(0)
    z_T = np.array([0.0, 0.0, -1.0])
    y_T = x_O - x_O.dot(z_T) * z_T
    y_T /= np.linalg.norm(y_T)
    R_WT = RotationMatrix(np.column_stack([np.cross(y_T, z_T), y_T, z_T]))
    # Grasp with the pads' centre 2 cm below the box top.
    p_grasp = X_WO.translation() + [0, 0, config.box_size[2] / 2 - 0.02]
    keyframes = [panda.Q_HOME.copy()]
    for dz in (config.pregrasp_height, 0.0, config.lift_height):
        X_WT = RigidTransform(R_WT, p_grasp + [0, 0, dz])
        keyframes.append(
            solve_tcp_ik(robot=robot, model=model, X_WTcp=X_WT, q_seed=keyframes[-1])
        )
    return keyframes


def run_station_demo(
    config: StationDemoConfig,
    *,
    video: str | Path | None = None,
    plant: MultibodyPlantConfig | None = None,
) -> StationDemoResult:
    """Builds the scene and station, runs the scripted grasp, optionally records.
    ``plant``: the station's physics settings (default StationConfig's), e.g. to
    check that a grasp holds at another time step."""
    scene = demo_scene(config)
    home, pregrasp, grasp, lift = grasp_keyframes(scene, config)
    t = np.cumsum([0.0, *config.durations])
    # Stop at each keyframe (zero velocity knots); hold during the close.
    q_knots = np.column_stack([home, pregrasp, grasp, grasp, lift, lift])
    q_traj = PiecewisePolynomial.CubicHermite(t, q_knots, np.zeros_like(q_knots))
    open_w = 2 * panda.FINGER_MAX
    width_traj = PiecewisePolynomial.FirstOrderHold(
        [0.0, t[2], t[3], t[-1]], np.array([[open_w, open_w, 0.0, 0.0]])
    )

    station_config = StationConfig(
        scene_cameras=[video_camera()] if video else [],
        **({} if plant is None else {"plant": plant}),
    )
    station = MakeStation(scene=scene, config=station_config)
    diagram, recorder = MakeTrajectoryFollowingDiagram(
        station=station,
        q_traj=q_traj,
        width_traj=width_traj,
        video_camera_name="video" if video else None,
    )
    context = diagram.CreateDefaultContext()
    station.start_episode(context, seed=config.seed)
    clouds = station.perception.GetOutputPort("segmented_clouds").Eval(
        station.perception.GetMyContextFromRoot(context)
    )
    plant_context = station.plant.GetMyContextFromRoot(context)
    target_body = station.plant.get_body(station.scene_bodies.target)
    z0 = target_body.EvalPoseInWorld(plant_context).translation()[2]

    simulator = Simulator(diagram, context)
    start = time.perf_counter()
    simulator.AdvanceTo(t[-1])
    wall = time.perf_counter() - start
    lift_m = float(target_body.EvalPoseInWorld(plant_context).translation()[2] - z0)
    success = lift_m >= 0.05
    video_path = str(recorder.save(video)) if recorder is not None else None
    return StationDemoResult(
        success=success,
        lift_m=lift_m,
        sim_time_s=float(t[-1]),
        wall_time_s=wall,
        real_time_factor=float(t[-1] / wall),
        target_points_seen_at_start=clouds.target_W.raw_count,
        video=video_path,
        seed=config.seed,
        failure_reason="" if success else f"object lifted only {lift_m:.3f} m",
    )
