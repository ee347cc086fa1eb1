"""The video camera of an episode that begins with a reach (the deployed pipeline):
while the arm travels from its initial configuration to the skill's start, the
camera frames both the hand (TCP) and the target, following the hand; when the reach
ends it settles, over SETTLE_S, on the target's neighbourhood as
station.action_video_camera frames it for the skill (0.55 m away).

The camera looks along the action camera's fixed direction throughout; only where it
aims and how far back it stands change, so the view does not swing about.
"""

import dataclasses as dc

import numpy as np
from pydrake.common.value import Value
from pydrake.geometry import FrameId, QueryObject
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.sensors import CameraConfig, ImageRgba8U

from w2s_drake.robot import panda
from w2s_drake.station.station import action_view, look_at

# After the reach ends, the camera moves to the skill's framing over this, s.
SETTLE_S = 1.0
# During the reach, the framed points (the TCP, the target's neighbourhood) lie
# within a sphere whose radius, seen from the camera's distance, spans this fraction
# of the half vertical field of view: any point in the sphere is then in the frame.
FRAME_FRACTION = 0.6
# The target's neighbourhood framed with the TCP: from this far below the target's
# origin (the bottom of a 10 cm object standing there) to the action camera's aim
# point above it, m.
BELOW_TARGET = 0.05


def reach_view(
    p_WTarget,
    p_WTcp,
    *,
    fov_y_rad: float,
    weight: float = 1.0,
    side: str = "front",
    distance: float = 0.55,
) -> RigidTransform:
    """X_WC of the reach camera with the TCP at p_WTcp.

    At ``weight`` 1 (the reach) it aims at the centre of the TCP and the target's
    neighbourhood (BELOW_TARGET under the target up to the action camera's aim point
    15 cm above it), backed off along the action camera's direction until all of
    them are in the frame (no nearer than ``distance``); at weight 0 it is the
    action camera (station.action_video_camera with ``distance`` and ``side``); in
    between, the aim point and the distance are blended linearly.
    """
    p_aim, u_W = action_view(p_WTarget, side=side)
    framed = np.array(
        [
            np.asarray(p_WTarget, dtype=float) - [0.0, 0.0, BELOW_TARGET],
            p_aim,
            np.asarray(p_WTcp, dtype=float),
        ]
    )
    centre = (framed.min(axis=0) + framed.max(axis=0)) / 2
    radius = float(np.linalg.norm(framed - centre, axis=1).max())
    # A sphere of radius r at distance d spans at most asin(r / d) off the axis.
    both = max(distance, radius / np.sin(FRAME_FRACTION * fov_y_rad / 2))
    w = float(np.clip(weight, 0.0, 1.0))
    p_WA = p_aim + w * (centre - p_aim)
    d = distance + w * (both - distance)
    return look_at(p_WA + d * u_W, p_WA)


class ReachCamera(LeafSystem):
    """Renders the scene's RGB image from reach_view's pose: the hand and the target
    framed together until the reach ends (a per-context parameter, set by
    ``set_reach_end``; default: no reach, the action camera from the start).

    .. pydrake_system::

        name: ReachCamera
        input_ports:
        - query_object
        output_ports:
        - rgb_image

    Args:
        camera: the action camera's CameraConfig (station.action_video_camera: its
            image size, intrinsics and renderer; its pose is replaced).
        p_WTarget: the target the action camera was framed on, m.
        tcp_frame: SceneGraph's frame F the TCP is fixed in (the hand body's).
        X_FTcp: the TCP in F.
        world_frame: SceneGraph's world frame.
        side, distance: as action_video_camera.
    """

    def __init__(
        self,
        *,
        camera: CameraConfig,
        p_WTarget,
        tcp_frame: FrameId,
        X_FTcp: RigidTransform,
        world_frame: FrameId,
        side: str = "front",
        distance: float = 0.55,
    ):
        super().__init__()
        self._color, _ = camera.MakeCameras()
        intrinsics = self._color.core().intrinsics()
        self._fov_y = float(intrinsics.fov_y())
        self._p_WT = np.asarray(p_WTarget, dtype=float)
        self._tcp_frame, self._X_FTcp = tcp_frame, X_FTcp
        self._world = world_frame
        self._side, self._distance = side, distance
        self._query_port = self.DeclareAbstractInputPort(
            "query_object", Value(QueryObject())
        )
        # When the reach ends in this context's episode, s (-inf: no reach).
        self._reach_end = self.DeclareNumericParameter(BasicVector([-np.inf]))
        width, height = camera.width, camera.height
        self.DeclareAbstractOutputPort(
            "rgb_image",
            lambda: Value(ImageRgba8U(width, height)),
            self._render,
        )

    def set_reach_end(self, context, t: float) -> None:
        """The reach of this context's episode ends at time t, s."""
        context.get_mutable_numeric_parameter(self._reach_end).SetAtIndex(0, t)

    def weight(self, context) -> float:
        """reach_view's weight at the context's time: 1 during the reach, down to 0
        over SETTLE_S after it."""
        end = context.get_numeric_parameter(self._reach_end).GetAtIndex(0)
        t = context.get_time()
        if t < end:
            return 1.0
        return float(max(0.0, 1.0 - (t - end) / SETTLE_S))

    def X_WCamera(self, context) -> RigidTransform:
        """The camera's pose at the context's state."""
        query = self._query_port.Eval(context)
        X_WTcp = query.GetPoseInWorld(self._tcp_frame) @ self._X_FTcp
        return reach_view(
            self._p_WT,
            X_WTcp.translation(),
            fov_y_rad=self._fov_y,
            weight=self.weight(context),
            side=self._side,
            distance=self._distance,
        )

    def _render(self, context, output) -> None:
        query = self._query_port.Eval(context)
        image = query.RenderColorImage(
            self._color, self._world, self.X_WCamera(context)
        )
        output.set_value(image)


@dc.dataclass(frozen=True)
class ReachFraming:
    """What a ReachCamera films: the action camera's CameraConfig
    (station.action_video_camera), the target it is framed on (m), its side."""

    camera: CameraConfig
    p_WTarget: tuple[float, float, float]
    side: str = "front"


def AddReachCamera(*, builder, station, framing: ReachFraming) -> ReachCamera:
    """Adds a ReachCamera named "reach_camera" for ``station`` to ``builder``;
    returns it (its query_object input is for the caller to connect)."""
    plant = station.plant
    hand = plant.GetBodyByName("panda_hand", station.panda.instance)
    return builder.AddNamedSystem(
        "reach_camera",
        ReachCamera(
            camera=framing.camera,
            p_WTarget=framing.p_WTarget,
            tcp_frame=plant.GetBodyFrameIdOrThrow(hand.index()),
            X_FTcp=panda.X_HandTcp,
            world_frame=station.scene_graph.world_frame_id(),
            side=framing.side,
        ),
    )
