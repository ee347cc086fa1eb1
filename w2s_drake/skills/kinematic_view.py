"""A scene with the arm posed kinematically: at any joint configuration q, whether the
arm keeps a clearance from the scene, where the wrist camera is, what it sees (the
label image, occlusion included) and the segmented clouds it would perceive.

It serves the start sampler and the scene observation; nothing is simulated (objects
stay where the scene puts them). A place scene's held object travels with the hand,
so it is never an obstacle here. Without ``held`` it is moved far behind the robot
(a place scene checked without its grasp: the arm's hand is then empty). With
``held`` (the place rollouts and pipeline, observation and starts alike; a
planning.HandAttachment: the grasp X_EO and the fingers' width), it is in the hand
at every q: the collision checks count it as part of the robot (its
clearance from the scene and the arm) and it occludes the wrist camera as it would
in the episode; its points are in no cloud: the station's perception gives it no
role, and the points that label noise at its silhouette moves onto another
object's label are removed too (``clouds``: every point inside the held object's
box in the hand, padded by HELD_PAD; the robot knows what it holds, as a real
robot filters its own body out of its clouds).
"""

from __future__ import annotations

import copy
import dataclasses as dc

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from w2s_drake.perception.point_cloud import Cloud, SegmentedClouds
from w2s_drake.planning.collision_checker import HandAttachment
from w2s_drake.planning.planner import MakePandaCollisionChecker
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.robot import panda
from w2s_drake.robot.inverse_kinematics import IkError, solve_tcp_ik
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.placement import collision_points
from w2s_drake.skills.start_pose import X_TcpCamera
from w2s_drake.station.station import (
    MakeRobotDiagram,
    MakeStation,
    SetPandaPositions,
    StationConfig,
)

# Points this close to the held object's box are its own, m (1 cm, the depth
# noise's scale).
HELD_PAD = 0.01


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
        held: place only: the held object in the hand at every q (module
            docstring); None: no held object anywhere near.
    """

    def __init__(
        self,
        *,
        scene: sp.SceneSpec,
        margin_m: float,
        held: HandAttachment | None = None,
    ):
        self.scene, self.held = scene, held
        target = skill_target(scene)
        #: The skill target's centre (its frame's origin) in the world, m.
        self.p_WT = np.asarray(target.X_WO.GetDeterministicValue().translation())
        posed = without_held_object(scene)
        if held is not None and (
            scene.task != "place"
            or scene.target is None
            or held.name != scene.target.name
        ):
            raise ValueError("the held object must be the target of a place scene")
        self.checker = MakePandaCollisionChecker(
            scene=posed, config=PlannerConfig(clearance=margin_m), attached=held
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
        self._held_body = (
            None
            if held is None
            else self.station.plant.get_body(self.station.scene_bodies.target)
        )
        if held is not None:
            # The held object's box in its frame O (its collision geometry's).
            points_O = collision_points(scene.target.shape, None)
            self._held_box_O = (points_O.min(axis=0), points_O.max(axis=0))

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
            gripper_width=2 * panda.FINGER_MAX
            if self.held is None
            else self.held.width,
        )
        if self._held_body is not None:
            X_WTcp, _ = self.checker.tcp_pose_and_jacobian(q)
            self.station.plant.SetFreeBodyPose(
                self._plant_context, self._held_body, X_WTcp @ self.held.X_EO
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
        clouds = port.Eval(self._perception_context)
        if self.held is None:
            return clouds
        X_WTcp, _ = self.checker.tcp_pose_and_jacobian(q)
        X_OW = (X_WTcp @ self.held.X_EO).inverse()
        return dc.replace(
            clouds,
            target_W=self._off_held(clouds.target_W, X_OW),
            obstacles_W=self._off_held(clouds.obstacles_W, X_OW),
        )

    def _off_held(self, cloud: Cloud | None, X_OW: RigidTransform) -> Cloud | None:
        """``cloud`` without its points inside the held object's padded box (world
        cloud; X_OW: the world in the held object's frame)."""
        if cloud is None or cloud.empty:
            return cloud
        p_O = cloud.points.astype(float) @ X_OW.rotation().matrix().T
        p_O += X_OW.translation()
        lo, hi = self._held_box_O
        inside = np.all((p_O > lo - HELD_PAD) & (p_O < hi + HELD_PAD), axis=1)
        if not inside.any():
            return cloud
        kept = cloud.points[~inside]
        raw = int(round(cloud.raw_count * len(kept) / len(cloud.points)))
        return Cloud(points=kept, raw_count=raw if len(kept) else 0)
