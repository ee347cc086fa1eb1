"""Sensor noise: structured-light depth noise, camera extrinsic error, label noise.

The depth model is the one of Handa et al. 2014 ("A benchmark for RGB-D visual
odometry, 3D reconstruction and SLAM", ICL-NUIM), after Barron & Malik 2013: each pixel
reads the depth at a Gaussian-shifted pixel (sigma 1/2 px), then the depth is turned
into disparity d = bf / z, perturbed with Gaussian noise (sigma 1/6 disparity unit),
and quantised to integer disparity before being turned back into depth:

    z_noisy = bf / round(bf / z(u + du, v + dv) + N(0, sigma_d^2) + 1/2)

with bf = 35130 when z is in cm (Kinect v1), i.e. 351.30 with z in metres. Every
function takes an explicit ``rng`` and returns its input unchanged when disabled.
"""

import dataclasses as dc
import functools

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from scipy import ndimage, special


@dc.dataclass
class DepthNoiseConfig:
    """Kinect-like depth noise (Handa et al. 2014)."""

    enabled: bool = True
    # Std of the pixel shift, px.
    pixel_shift_sigma_px: float = 0.5
    # Std of the disparity noise, in disparity units.
    disparity_sigma: float = 1.0 / 6.0
    # Baseline times focal length, disparity units times metres (35130 units cm).
    baseline_focal: float = 351.30

    def __post_init__(self):
        if self.pixel_shift_sigma_px < 0 or self.disparity_sigma < 0:
            raise ValueError(f"noise sigmas must be >= 0, got {self}")
        if self.baseline_focal <= 0:
            raise ValueError(f"baseline_focal must be > 0, got {self.baseline_focal}")


@dc.dataclass
class ExtrinsicNoiseConfig:
    """Error of the camera pose used to back-project, drawn once per episode."""

    enabled: bool = True
    translation_sigma_m: float = 0.002
    rotation_sigma_deg: float = 0.5

    def __post_init__(self):
        if self.translation_sigma_m < 0 or self.rotation_sigma_deg < 0:
            raise ValueError(f"extrinsic noise sigmas must be >= 0, got {self}")


@dc.dataclass
class SegmentationNoiseConfig:
    """Imperfect segmentation: per-object boundary erosion/dilation, label flips."""

    enabled: bool = True
    # Each object's mask is eroded or dilated by 0..max px, drawn per object.
    max_boundary_px: int = 1
    # Fraction of the pixels within ``flip_band_px`` of a label boundary that take the
    # label of a random pixel up to that far away (segmenters err at boundaries; a flip
    # far from any boundary would be an outlier that FPS then always picks).
    flip_fraction: float = 0.1
    flip_band_px: int = 2

    def __post_init__(self):
        if self.max_boundary_px < 0:
            raise ValueError(
                f"max_boundary_px must be >= 0, got {self.max_boundary_px}"
            )
        if not 0.0 <= self.flip_fraction <= 1.0:
            raise ValueError(
                f"flip_fraction must be in [0, 1], got {self.flip_fraction}"
            )


_QUANTILES = 4096


@functools.lru_cache(maxsize=8)
def _shift_table(sigma_px: float) -> np.ndarray:
    """The pixel shift rint(N(0, sigma^2)) at _QUANTILES equal-probability levels."""
    p = (np.arange(_QUANTILES) + 0.5) / _QUANTILES
    return np.rint(sigma_px * special.ndtri(p)).astype(np.intp)


def add_depth_noise(
    depth: np.ndarray, *, rng: np.random.Generator, config: DepthNoiseConfig
) -> np.ndarray:
    """Returns a noisy copy of an (H, W) depth image in metres.

    Pixels without a return (0, inf or NaN) stay without a return (0); a shifted pixel
    that lands on such a pixel loses its return too, as at real depth edges.
    """
    depth = np.asarray(depth, dtype=np.float32)
    if depth.ndim != 2:
        raise ValueError(f"depth must be (H, W), got shape {depth.shape}")
    if not config.enabled:
        return depth.copy()
    h, w = depth.shape
    # Nearest-pixel shift: reads never mix the depths of two surfaces. The rounded
    # Gaussian shift is drawn through its quantile table (4096 levels), ~4x faster
    # than rounding float Gaussians.
    levels = rng.integers(0, _QUANTILES, size=(2, h * w), dtype=np.uint16)
    shift = _shift_table(config.pixel_shift_sigma_px)[levels]
    rows = np.clip(np.arange(h).repeat(w) + shift[0], 0, h - 1)
    cols = np.clip(np.tile(np.arange(w), h) + shift[1], 0, w - 1)
    z = depth.ravel()[rows * w + cols].reshape(h, w)
    valid = np.isfinite(z) & (z > 0)
    out = np.zeros_like(depth)
    bf = np.float32(config.baseline_focal)
    zv = z[valid]
    noise = rng.standard_normal(size=zv.shape, dtype=np.float32)
    disparity = np.round(bf / zv + noise * np.float32(config.disparity_sigma) + 0.5)
    # A disparity rounded to 0 is a point at infinity: no return.
    out[valid] = np.where(disparity > 0, bf / np.maximum(disparity, 1), 0)
    return out


def sample_extrinsic_error(
    *, rng: np.random.Generator, config: ExtrinsicNoiseConfig
) -> RigidTransform:
    """Draws X_CCn: the pose of the believed camera frame in the true one."""
    if not config.enabled:
        return RigidTransform()
    axis_angle = rng.normal(0.0, np.deg2rad(config.rotation_sigma_deg), 3)
    angle = float(np.linalg.norm(axis_angle))
    R = RotationMatrix()
    if angle > 0:
        from pydrake.common.eigen_geometry import AngleAxis

        R = RotationMatrix(AngleAxis(angle, axis_angle / angle))
    return RigidTransform(R, rng.normal(0.0, config.translation_sigma_m, 3))


def corrupt_labels(
    labels: np.ndarray,
    *,
    rng: np.random.Generator,
    config: SegmentationNoiseConfig,
    object_labels: np.ndarray | None = None,
) -> np.ndarray:
    """Returns a copy of an (H, W) integer label image with segmentation errors.

    Args:
        labels: the true labels.
        rng: the random generator.
        config: the noise model.
        object_labels: labels whose masks get boundary errors (default: every label
            but 0 in the image).
    """
    labels = np.asarray(labels)
    if labels.ndim != 2:
        raise ValueError(f"labels must be (H, W), got shape {labels.shape}")
    out = labels.copy()
    if not config.enabled:
        return out
    if labels.min(initial=0) < 0:
        raise ValueError("labels must be non-negative")
    # One pass for every label's bounding box (None for labels not in the image).
    boxes = ndimage.find_objects(labels.astype(np.int32))
    present = np.array([i + 1 for i, b in enumerate(boxes) if b is not None])
    if object_labels is None:
        object_labels = present
    if config.max_boundary_px > 0:
        k_max = config.max_boundary_px
        h, w = labels.shape
        for label in object_labels:
            if not 0 < label <= len(boxes) or boxes[label - 1] is None:
                continue
            k = int(rng.integers(-k_max, k_max + 1))
            if k == 0:
                continue
            # Work in the object's bounding box grown by k_max px: the same result,
            # at a fraction of the cost of whole-image morphology.
            rs, cs = boxes[label - 1]
            r0, r1 = max(rs.start - k_max, 0), min(rs.stop + k_max, h)
            c0, c1 = max(cs.start - k_max, 0), min(cs.stop + k_max, w)
            crop = labels[r0:r1, c0:c1]
            out_crop = out[r0:r1, c0:c1]
            mask = crop == label
            if k > 0:  # dilate: the object bleeds into its neighbours
                grown = ndimage.binary_dilation(mask, iterations=k)
                out_crop[grown & ~mask] = label
            else:  # erode: its boundary takes a neighbouring label (what is behind)
                boundary = mask & ~ndimage.binary_erosion(mask, iterations=-k)
                others = np.where(mask, -1, crop.astype(np.int32))
                neighbour = ndimage.maximum_filter(others, size=2 * (-k) + 1)
                fill = boundary & (neighbour >= 0)
                out_crop[fill] = neighbour[fill]
    if config.flip_fraction > 0:
        band = config.flip_band_px
        edges = np.zeros(labels.shape, bool)
        edges[:, 1:] |= labels[:, 1:] != labels[:, :-1]
        edges[1:, :] |= labels[1:, :] != labels[:-1, :]
        if not edges.any():
            return out
        near = ndimage.maximum_filter(edges, size=2 * band + 1)
        rows, cols = np.nonzero(
            near & (rng.random(labels.shape) < config.flip_fraction)
        )
        h, w = labels.shape
        src_r = np.clip(rows + rng.integers(-band, band + 1, len(rows)), 0, h - 1)
        src_c = np.clip(cols + rng.integers(-band, band + 1, len(cols)), 0, w - 1)
        out[rows, cols] = labels[src_r, src_c]
    return out
