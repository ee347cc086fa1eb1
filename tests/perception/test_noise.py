"""Depth, extrinsic and segmentation noise models."""

import numpy as np
import pytest

from w2s_drake.perception.noise import (
    DepthNoiseConfig,
    ExtrinsicNoiseConfig,
    SegmentationNoiseConfig,
    add_depth_noise,
    corrupt_labels,
    sample_extrinsic_error,
)


def _plane(z=0.5, h=60, w=80):
    depth = np.full((h, w), z, dtype=np.float32)
    depth[:, :5] = np.inf  # no return
    depth[:5, :] = 0.0  # too close
    return depth


def test_disabled_noise_is_identity():
    depth = _plane()
    out = add_depth_noise(
        depth, rng=np.random.default_rng(0), config=DepthNoiseConfig(enabled=False)
    )
    np.testing.assert_array_equal(out, depth)
    labels = np.arange(12).reshape(3, 4)
    out = corrupt_labels(
        labels,
        rng=np.random.default_rng(0),
        config=SegmentationNoiseConfig(enabled=False),
    )
    np.testing.assert_array_equal(out, labels)
    X = sample_extrinsic_error(
        rng=np.random.default_rng(0), config=ExtrinsicNoiseConfig(enabled=False)
    )
    np.testing.assert_array_equal(X.GetAsMatrix4(), np.eye(4))


def test_depth_noise_is_quantised_in_disparity_and_grows_with_depth():
    config = DepthNoiseConfig(pixel_shift_sigma_px=0.0)
    rng = np.random.default_rng(1)
    errors = {}
    for z in (0.3, 1.0, 2.0):
        out = add_depth_noise(
            np.full((100, 100), z, np.float32), rng=rng, config=config
        )
        disparity = config.baseline_focal / out
        # Every reading is bf / integer disparity.
        np.testing.assert_allclose(disparity, np.round(disparity), atol=1e-3)
        errors[z] = np.abs(out - z).mean()
    # Quantisation step ~ z^2 / bf: about 3 mm at 1 m, 1.1 cm at 2 m.
    assert errors[0.3] < errors[1.0] < errors[2.0]
    assert 0.5e-3 < errors[1.0] < 3e-3
    assert 4e-3 < errors[2.0] < 1.2e-2


def test_depth_noise_keeps_missing_returns_missing():
    depth = _plane()
    out = add_depth_noise(
        depth,
        rng=np.random.default_rng(2),
        config=DepthNoiseConfig(pixel_shift_sigma_px=0.0),
    )
    assert np.all(out[:, :5] == 0.0) and np.all(out[:5, :] == 0.0)
    assert np.all(np.isfinite(out))


def test_pixel_shift_blurs_depth_edges():
    depth = np.full((50, 50), 1.0, np.float32)
    depth[:, 25:] = 0.5
    out = add_depth_noise(
        depth,
        rng=np.random.default_rng(3),
        config=DepthNoiseConfig(pixel_shift_sigma_px=1.0, disparity_sigma=0.0),
    )
    # Far from the edge nothing moves beyond quantisation; at the edge some pixels swap.
    assert np.abs(out[:, :20] - 1.0).max() < 5e-3
    edge = out[:, 24:27]
    assert (np.abs(edge - 1.0) < 5e-3).any() and (np.abs(edge - 0.5) < 5e-3).any()
    assert (np.abs(out[:, 25] - 1.0) < 5e-3).sum() > 3


def test_noise_is_deterministic_under_a_seed():
    depth = _plane()
    a = add_depth_noise(depth, rng=np.random.default_rng(7), config=DepthNoiseConfig())
    b = add_depth_noise(depth, rng=np.random.default_rng(7), config=DepthNoiseConfig())
    c = add_depth_noise(depth, rng=np.random.default_rng(8), config=DepthNoiseConfig())
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_extrinsic_error_has_the_configured_scale():
    config = ExtrinsicNoiseConfig(translation_sigma_m=0.01, rotation_sigma_deg=2.0)
    rng = np.random.default_rng(4)
    samples = [sample_extrinsic_error(rng=rng, config=config) for _ in range(400)]
    t = np.array([X.translation() for X in samples])
    angles = np.array([X.rotation().ToAngleAxis().angle() for X in samples])
    assert t.std() == pytest.approx(0.01, rel=0.15)
    # The angle of a 3-D isotropic Gaussian rotation vector: mean sigma*sqrt(8/pi).
    assert angles.mean() == pytest.approx(
        np.deg2rad(2.0) * np.sqrt(8 / np.pi), rel=0.15
    )


def test_segmentation_noise_moves_boundaries_and_flips_a_fraction():
    labels = np.zeros((60, 60), dtype=np.int16)
    labels[20:40, 20:40] = 5
    rng = np.random.default_rng(5)
    config = SegmentationNoiseConfig(max_boundary_px=2, flip_fraction=0.0)
    areas = set()
    for _ in range(20):
        out = corrupt_labels(
            labels, rng=rng, config=config, object_labels=np.array([5])
        )
        areas.add(int((out == 5).sum()))
        # Errors only near the boundary: the core and far background never change.
        assert np.all(out[24:36, 24:36] == 5) and np.all(out[:15] == 0)
    assert min(areas) < 400 < max(areas)
    flips = corrupt_labels(
        labels,
        rng=rng,
        config=SegmentationNoiseConfig(max_boundary_px=0, flip_fraction=0.5),
    )
    changed = flips != labels
    # Flips happen only within the 2 px band around the boundary, to a nearby label.
    assert 10 < changed.sum() < 0.5 * 4 * 20 * 5
    rows, cols = np.nonzero(changed)
    assert (
        rows.min() >= 18 and rows.max() <= 41 and cols.min() >= 18 and cols.max() <= 41
    )


def test_bad_configs_are_rejected_with_the_value():
    with pytest.raises(ValueError, match="flip_fraction"):
        SegmentationNoiseConfig(flip_fraction=2.0)
    with pytest.raises(ValueError, match="sigma"):
        DepthNoiseConfig(disparity_sigma=-1.0)
    with pytest.raises(ValueError, match=r"\(H, W\)"):
        add_depth_noise(
            np.zeros(5), rng=np.random.default_rng(0), config=DepthNoiseConfig()
        )
