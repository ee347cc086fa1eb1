"""The reach camera (station/reach_camera.py): during the reach it frames both the
hand (TCP) and the target, which the action camera alone does not, and after it
settles continuously on the action camera (projected through the camera's own
intrinsics, as test_action_video_camera does); in a diagram it follows the station's
TCP and renders."""

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder

from w2s_drake.scenes import spec as sp
from w2s_drake.station.reach_camera import (
    SETTLE_S,
    AddReachCamera,
    ReachFraming,
    reach_view,
)
from w2s_drake.station.station import MakeStation, StationConfig, action_video_camera


def _in_frame(camera, X_WC, p_W) -> np.ndarray:
    """Whether each world point (N, 3) is in the image of ``camera`` posed at X_WC
    (in front of it, inside the pinhole's image)."""
    p_C = (X_WC.inverse() @ np.atleast_2d(p_W).T).T
    z = np.maximum(p_C[:, 2], 1e-9)
    u = camera.focal_x() * p_C[:, 0] / z + camera.width / 2
    v = camera.focal_y() * p_C[:, 1] / z + camera.height / 2
    inside = (u >= 0) & (u <= camera.width) & (v >= 0) & (v <= camera.height)
    return (p_C[:, 2] > 0) & inside


def _fov_y(camera) -> float:
    return 2 * np.arctan(camera.height / 2 / camera.focal_y())


@pytest.mark.parametrize("side", ["front", "robot"])
@pytest.mark.parametrize("p_WT", [(0.55, 0.0, 0.05), (0.4, -0.35, 0.2)])
@pytest.mark.parametrize("p_WTcp", [(0.1, 0.3, 0.75), (0.3, 0.0, 0.6)])
def test_the_reach_frames_hand_and_target_then_settles_on_the_action(
    side, p_WT, p_WTcp
):
    camera = action_video_camera(p_WT, side=side)
    fov = _fov_y(camera)
    X_action = camera.X_PB.GetDeterministicValue()
    # A 10 cm object at the target and the hand at the reach's start.
    points = np.array([np.add(p_WT, [0, 0, -0.05]), np.add(p_WT, [0, 0, 0.05])])
    points = np.vstack([points, p_WTcp])
    X_reach = reach_view(p_WT, p_WTcp, fov_y_rad=fov, side=side)
    assert np.all(_in_frame(camera, X_reach, points))
    # The action camera alone loses the hand there.
    assert not _in_frame(camera, X_action, points)[2]
    # The settled view is the action camera's; the way there is continuous.
    X_settled = reach_view(p_WT, p_WTcp, fov_y_rad=fov, weight=0.0, side=side)
    assert X_settled.IsNearlyEqualTo(X_action, 1e-9)
    positions = [
        reach_view(p_WT, p_WTcp, fov_y_rad=fov, weight=w, side=side).translation()
        for w in np.linspace(0.0, 1.0, 51)
    ]
    assert np.max(np.linalg.norm(np.diff(positions, axis=0), axis=1)) < 0.05


def test_the_reach_camera_follows_the_stations_tcp_and_renders():
    p_WT = (0.55, 0.0, 0.05)
    target = sp.SceneObject(
        name="target",
        shape=sp.Box(size=[0.05, 0.05, 0.1]),
        X_WO=Transform(RigidTransform(p_WT)),
    )
    station = MakeStation(
        scene=sp.SceneSpec(env_type=1, task="grasp", target=target),
        config=StationConfig(),
    )
    camera = action_video_camera(p_WT, width=160, height=120)
    builder = DiagramBuilder()
    plant_station = builder.AddNamedSystem("station", station.diagram)
    reach_camera = AddReachCamera(
        builder=builder, station=station, framing=ReachFraming(camera, p_WT)
    )
    builder.Connect(
        plant_station.GetOutputPort("query_object"),
        reach_camera.GetInputPort("query_object"),
    )
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    station.set_default_state(context)
    camera_context = reach_camera.GetMyMutableContextFromRoot(context)
    plant = station.plant
    X_WTcp = plant.GetFrameByName(
        station.panda.tcp_frame, station.panda.instance
    ).CalcPoseInWorld(plant.GetMyContextFromRoot(context))
    fov = _fov_y(camera)
    # No reach: the action camera from the start.
    assert reach_camera.X_WCamera(camera_context).IsNearlyEqualTo(
        camera.X_PB.GetDeterministicValue(), 1e-9
    )
    reach_end = 1.0
    reach_camera.set_reach_end(camera_context, reach_end)
    for t, weight in ((0.5, 1.0), (reach_end + SETTLE_S / 2, 0.5)):
        context.SetTime(t)
        expected = reach_view(p_WT, X_WTcp.translation(), fov_y_rad=fov, weight=weight)
        assert reach_camera.X_WCamera(camera_context).IsNearlyEqualTo(expected, 1e-9)
    # The TCP (the arm at the station's home configuration) is in the frame.
    context.SetTime(0.5)
    X_WC = reach_camera.X_WCamera(camera_context)
    assert _in_frame(camera, X_WC, X_WTcp.translation())[0]
    image = reach_camera.GetOutputPort("rgb_image").Eval(camera_context)
    assert image.data.shape == (120, 160, 4)
    assert len(np.unique(image.data[:, :, :3].reshape(-1, 3), axis=0)) > 10
