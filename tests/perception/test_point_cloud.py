"""Back-projection, segmentation into clouds, farthest point sampling."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from w2s_drake.perception.point_cloud import (
    CameraIntrinsics,
    CloudSizes,
    farthest_point_sample,
    segment_clouds,
)

INTRINSICS = CameraIntrinsics(width=80, height=60, fx=70.0, fy=70.0, cx=39.5, cy=29.5)


def _scene_images():
    depth = np.full((60, 80), 0.8, np.float32)  # table at 0.8 m
    labels = np.full((60, 80), 1, np.int16)  # 1 = table
    depth[20:40, 30:50] = 0.6
    labels[20:40, 30:50] = 7  # 7 = target
    depth[5:15, 5:15] = 0.7
    labels[5:15, 5:15] = 9  # 9 = obstacle
    labels[50:, :] = 2  # 2 = robot: dropped
    depth[0, :] = np.inf  # no returns
    return depth, labels


def test_back_projection_matches_the_pinhole_model():
    depth, labels = _scene_images()
    X_WC = RigidTransform(RollPitchYaw(0.3, -0.2, 1.0), [0.5, 0.1, 0.9])
    X_WE = RigidTransform([0.4, 0.0, 0.5])
    clouds = segment_clouds(
        depth=depth,
        labels=labels,
        label_roles={1: "table", 7: "target", 9: "obstacle"},
        rays_C=INTRINSICS.rays_C(),
        X_WC=X_WC,
        X_WE=X_WE,
        sizes=CloudSizes(target=100, obstacles=64, table=64),
        rng=np.random.default_rng(0),
    )
    assert clouds.target_W.raw_count == 400
    assert clouds.obstacles_W.raw_count == 100
    assert clouds.table_W.raw_count == 60 * 80 - 400 - 100 - 10 * 80 - 80 + 0
    p_C = np.array([X_WC.inverse() @ p for p in clouds.target_W.points.astype(float)])
    np.testing.assert_allclose(p_C[:, 2], 0.6, atol=1e-5)
    u = p_C[:, 0] / p_C[:, 2] * INTRINSICS.fx + INTRINSICS.cx
    v = p_C[:, 1] / p_C[:, 2] * INTRINSICS.fy + INTRINSICS.cy
    # Pixel (i, j) back-projects through its centre (i + 1/2, j + 1/2).
    np.testing.assert_allclose(u - 0.5, np.round(u - 0.5), atol=1e-4)
    assert round(u.min() - 0.5) == 30 and round(u.max() - 0.5) == 49
    assert round(v.min() - 0.5) == 20 and round(v.max() - 0.5) == 39
    # The same points in E.
    p_E = np.array([X_WE.inverse() @ p for p in clouds.target_W.points.astype(float)])
    np.testing.assert_allclose(clouds.target_E.points, p_E, atol=1e-5)


def test_a_camera_that_sees_no_target_gives_a_flagged_empty_cloud():
    depth, labels = _scene_images()
    labels[labels == 7] = 1
    clouds = segment_clouds(
        depth=depth,
        labels=labels,
        label_roles={1: "table", 7: "target", 9: "obstacle"},
        rays_C=INTRINSICS.rays_C(),
        X_WC=RigidTransform(),
        X_WE=RigidTransform(),
        sizes=CloudSizes(),
        rng=np.random.default_rng(0),
    )
    assert clouds.target_W.empty and clouds.target_E.empty
    assert clouds.target_W.points.shape == (0, 3)
    assert not clouds.table_W.empty


def test_fps_spreads_points_and_is_seeded():
    rng = np.random.default_rng(0)
    # A dense blob plus a few far points: FPS must pick the far ones.
    blob = rng.normal(0, 0.01, size=(2000, 3))
    far = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 0, 0]], float)
    points = np.vstack([blob, far]).astype(np.float32)
    idx = farthest_point_sample(points, 16, rng=np.random.default_rng(1))
    assert len(set(idx.tolist())) == 16
    assert set(range(2000, 2004)) <= set(idx.tolist())
    again = farthest_point_sample(points, 16, rng=np.random.default_rng(1))
    np.testing.assert_array_equal(idx, again)


def test_fps_with_too_few_points_repeats_and_says_so():
    points = np.random.default_rng(0).normal(size=(5, 3)).astype(np.float32)
    idx = farthest_point_sample(points, 12, rng=np.random.default_rng(0))
    assert len(idx) == 12 and set(idx.tolist()) == set(range(5))
    with pytest.raises(ValueError, match="positive"):
        farthest_point_sample(points, 0, rng=np.random.default_rng(0))


def test_mismatched_images_are_rejected():
    depth, labels = _scene_images()
    with pytest.raises(ValueError, match="same size"):
        segment_clouds(
            depth=depth[:10],
            labels=labels,
            label_roles={},
            rays_C=INTRINSICS.rays_C(),
            X_WC=RigidTransform(),
            X_WE=RigidTransform(),
            sizes=CloudSizes(),
            rng=np.random.default_rng(0),
        )


def test_the_target_cloud_is_the_same_when_only_it_is_asked_for():
    depth, labels = _scene_images()
    # Small sizes, so every role is presampled (random draws before the target's FPS).
    kw = dict(
        depth=depth,
        labels=labels,
        label_roles={1: "table", 7: "target", 9: "obstacle"},
        rays_C=INTRINSICS.rays_C(),
        X_WC=RigidTransform([0.1, 0.0, 0.9]),
        X_WE=RigidTransform([0.4, 0.0, 0.5]),
        sizes=CloudSizes(target=50, obstacles=16, table=32),
    )
    full = segment_clouds(**kw, rng=np.random.default_rng(3))
    target_only = segment_clouds(**kw, rng=np.random.default_rng(3), roles=("target",))
    np.testing.assert_array_equal(target_only.target_E.points, full.target_E.points)
    np.testing.assert_array_equal(target_only.target_W.points, full.target_W.points)
    assert target_only.obstacles_W is None and target_only.table_W is None
    assert full.obstacles_W.points.shape == (16, 3)
    with pytest.raises(ValueError, match="must name the target"):
        segment_clouds(**kw, rng=np.random.default_rng(3), roles=("obstacle",))
