"""The video camera framed on the action: a 10 cm object at the target fills a
sensible share of the frame, and the hand's approach above it and the lift stay in
view, from either side (projected through the camera's own intrinsics)."""

import numpy as np
import pytest

from w2s_drake.station.station import action_video_camera


def _pixels(camera, p_W: np.ndarray) -> np.ndarray:
    """(u, v) of world points (N, 3) in the camera's image (pinhole, z forward)."""
    X_WC = camera.X_PB.GetDeterministicValue()
    p_C = (X_WC.inverse() @ p_W.T).T
    assert np.all(p_C[:, 2] > 0)
    u = camera.focal_x() * p_C[:, 0] / p_C[:, 2] + camera.width / 2
    v = camera.focal_y() * p_C[:, 1] / p_C[:, 2] + camera.height / 2
    return np.column_stack([u, v])


@pytest.mark.parametrize("side", ["front", "robot"])
@pytest.mark.parametrize("p_WT", [(0.55, 0.0, 0.05), (0.4, -0.35, 0.2)])
def test_the_object_fills_a_share_and_the_approach_and_lift_stay_in_frame(side, p_WT):
    camera = action_video_camera(p_WT, side=side)
    p_WT = np.asarray(p_WT)
    # A 10 cm tall object standing at the target: its image height.
    uv = _pixels(camera, np.array([p_WT - [0, 0, 0.05], p_WT + [0, 0, 0.05]]))
    share = abs(uv[1, 1] - uv[0, 1]) / camera.height
    assert 0.11 < share < 0.4, share
    # The target, the hand 30 cm above it and 15 cm to a side (the approach), and
    # after the 10 cm lift.
    hand = [[0, 0, 0.3], [0.15, 0, 0.3], [-0.15, 0, 0.3], [0, 0.15, 0.3]]
    hand += [[0, -0.15, 0.3], [0, 0, 0.1]]
    uv = _pixels(camera, p_WT + np.array([[0, 0, 0], *hand]))
    assert np.all((uv >= 0) & (uv <= [camera.width, camera.height])), uv
