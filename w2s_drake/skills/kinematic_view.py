"""A scene with the arm posed kinematically: at any joint configuration q, whether the
arm keeps a clearance from the scene, where the wrist camera is, what it sees (the
label image, occlusion included) and the segmented clouds it would perceive.

It serves the start sampler and the scene observation; nothing is simulated (objects
stay where the scene puts them). A place scene's held object travels with the hand,
so it is no obstacle here: it is moved far behind the robot (its own clearance is
judged in physics, by the episode).
"""

from __future__ import annotations

import copy

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from w2s_drake.perception.point_cloud import SegmentedClouds
from w2s_drake.planning.planner import MakePandaCollisionChecker
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.robot import panda
from w2s_drake.robot.inverse_kinematics import IkError, solve_tcp_ik
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.start_pose import X_TcpCamera
from w2s_drake.station.station import (
    MakeRobotDiagram,
    MakeStation,
    SetPandaPositions,
    StationConfig,
)


def skill_target(scene: sp.SceneSpec) -> sp.SceneObject:
    """The object the skill's camera must see: the target, or the container."""
    if scene.task == "place":
        if scene.container is None:
            raise ValueError("a place scene needs a container")
        return scene.container
    return scene.require_target("the skill's camera")


def without_held_object(scene: sp.SceneSpec) -> sp.SceneSpec:
    """The scene for kinematic checks: a place scene's held object moved far behind
    the robot (see the module docstring); other scenes as they are."""
    if scene.task != "place":
        return scene
    scene = copy.deepcopy(scene)
    scene.target.X_WO = Transform(RigidTransform([-3.0, 0.0, 0.5]))
    return scene


class KinematicView:
    """The arm posed at q in a scene; builds, once, the planner's collision checker
    at ``margin_m``, the robot alone for IK, and a station for the wrist camera.

    Args:
        scene: the scene.
        margin_m: the robot-environment clearance ``collision_free`` demands, m.
    """

    def __init__(self, *, scene: sp.SceneSpec, margin_m: float):
        self.scene = scene
        target = skill_target(scene)
        #: The skill target's centre (its frame's origin) in the world, m.
        self.p_WT = np.asarray(target.X_WO.GetDeterministicValue().translation())
        posed = without_held_object(scene)
        self.checker = MakePandaCollisionChecker(
            scene=posed, config=PlannerConfig(clearance=margin_m)
        )
        self._robot, self._model = MakeRobotDiagram(scene=None)
        self.station = MakeStation(scene=posed, config=StationConfig())
        self._context = self.station.diagram.CreateDefaultContext()
        self.station.set_default_state(self._context)
        self._plant_context = self.station.plant.GetMyMutableContextFromRoot(
            self._context
        )
        self._sensor_context = self.station.wrist_sensor.GetMyContextFromRoot(
            self._context
        )
        self._perception_context = self.station.perception.GetMyMutableContextFromRoot(
            self._context
        )
        self._target_label = int(self.station.scene_bodies.bodies[target.name])

    def ik(self, X_WTcp: RigidTransform, *, q_seed=panda.Q_HOME) -> np.ndarray | None:
        """Joint angles putting the TCP at X_WTcp (5 mm, 0.05 rad), or None."""
        try:
            return solve_tcp_ik(
                robot=self._robot,
                model=self._model,
                X_WTcp=X_WTcp,
                q_seed=q_seed,
                position_tolerance=5e-3,
                angle_tolerance=0.05,
            )
        except IkError:
            return None

    def collision_free(self, q: np.ndarray) -> bool:
        """The arm at q keeps the margin from the scene (and from itself)."""
        return self.checker.check_config(q)

    def X_WCamera(self, q: np.ndarray) -> RigidTransform:
        """The wrist camera's pose at q."""
        X_WTcp, _ = self.checker.tcp_pose_and_jacobian(q)
        return X_WTcp @ X_TcpCamera

    def view_of_target(self, q: np.ndarray) -> tuple[float, float]:
        """(distance m, angle off the optical axis rad) of the target centre from the
        camera at q."""
        p_CT = self.X_WCamera(q).inverse() @ self.p_WT
        angle = float(np.arctan2(np.linalg.norm(p_CT[:2]), p_CT[2]))
        return float(np.linalg.norm(p_CT)), angle

    def _pose(self, q: np.ndarray) -> None:
        SetPandaPositions(
            plant=self.station.plant,
            plant_context=self._plant_context,
            model=self.station.panda,
            q=q,
            gripper_width=2 * panda.FINGER_MAX,
        )

    def target_pixels(self, q: np.ndarray) -> int:
        """Target pixels in the wrist label image with the arm at q (occlusion by
        any other object included)."""
        self._pose(q)
        port = self.station.wrist_sensor.label_image_output_port()
        labels = port.Eval(self._sensor_context).data
        return int(np.count_nonzero(labels == self._target_label))

    def clouds(self, q: np.ndarray, *, seed: int, frame: int = 0) -> SegmentedClouds:
        """The wrist perception's segmented clouds with the arm at q, noisy as in
        the station (noise seeded by ``seed`` and ``frame``)."""
        self._pose(q)
        self.station.perception.set_seed(self._perception_context, seed)
        # The perception's noise stream is indexed by the frame's time (30 Hz).
        self._context.SetTime(frame / 30.0)
        port = self.station.perception.GetOutputPort("segmented_clouds")
        return port.Eval(self._perception_context)
