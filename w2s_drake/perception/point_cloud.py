"""Depth + labels -> segmented point clouds (target, obstacles, table), FPS-resampled.

Clouds are numpy (N, 3) float32 arrays with the frame in the name (``target_E``). A
cloud always says how many points the camera really saw (``raw_count``); an empty one
is flagged (``empty``), never filled with NaN or zeros, and a cloud with fewer raw
points than asked is resampled with repeats, which ``raw_count < n`` tells.
"""

from __future__ import annotations

import dataclasses as dc

import fpsample
import numpy as np
from pydrake.math import RigidTransform

ROLES = ("target", "obstacle", "table")
# FPS runs on at most PRESAMPLE times the requested number of points.
PRESAMPLE = 4


@dc.dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics in pixels."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @staticmethod
    def from_camera_info(info) -> CameraIntrinsics:
        """From a pydrake.systems.sensors.CameraInfo."""
        return CameraIntrinsics(
            width=info.width(),
            height=info.height(),
            fx=info.focal_x(),
            fy=info.focal_y(),
            cx=info.center_x(),
            cy=info.center_y(),
        )

    def rays_C(self) -> np.ndarray:
        """(H, W, 3) ray directions with unit z, in the camera frame C.

        Drake 1.51's RenderEngineVtk renders pixel (u, v) along the ray through
        (u + 1/2, v + 1/2) with the principal point (cx, cy) = (w/2 - 1/2, h/2 - 1/2)
        of CameraInfo: measured by tests/perception/test_render_convention.py, which
        fails if Drake changes it.
        """
        u, v = np.meshgrid(np.arange(self.width) + 0.5, np.arange(self.height) + 0.5)
        rays = np.stack(
            [(u - self.cx) / self.fx, (v - self.cy) / self.fy, np.ones_like(u, float)],
            axis=-1,
        )
        return rays.astype(np.float32)


@dc.dataclass
class Cloud:
    """A point cloud resampled to a fixed size."""

    # (n, 3) float32 points; (0, 3) when empty.
    points: np.ndarray
    # Points the camera saw before resampling.
    raw_count: int

    @property
    def empty(self) -> bool:
        return self.raw_count == 0


@dc.dataclass
class SegmentedClouds:
    """The clouds of one wrist-camera frame. The obstacle and table clouds are None
    where they were not asked for (segment_clouds' ``roles``)."""

    target_W: Cloud
    target_E: Cloud
    obstacles_W: Cloud | None
    table_W: Cloud | None


def farthest_point_sample(
    points: np.ndarray, n: int, *, rng: np.random.Generator
) -> np.ndarray:
    """Indices of n points chosen by farthest point sampling, from a random start.

    Uses fpsample's bucket k-d line FPS (exact FPS, C++); fewer than n points gives
    every index once plus random repeats.
    """
    m = len(points)
    if n <= 0:
        raise ValueError(f"n must be positive, got {n}")
    if m == 0:
        return np.zeros(0, dtype=np.intp)
    if m <= n:
        extra = rng.integers(0, m, size=n - m)
        return np.concatenate([np.arange(m), extra]).astype(np.intp)
    start = int(rng.integers(0, m))
    height = 5 if m > 2000 else 3
    idx = fpsample.bucket_fps_kdline_sampling(
        np.ascontiguousarray(points, dtype=np.float32), n, h=height, start_idx=start
    )
    return np.asarray(idx, dtype=np.intp)


def resample(
    points: np.ndarray,
    n: int,
    *,
    rng: np.random.Generator,
    raw_count: int | None = None,
) -> Cloud:
    """A Cloud of exactly n points (or an empty one) from raw points.

    ``raw_count`` is what the camera saw, if ``points`` is already a subset of it.
    """
    raw_count = len(points) if raw_count is None else raw_count
    if len(points) == 0:
        return Cloud(points=np.zeros((0, 3), np.float32), raw_count=0)
    idx = farthest_point_sample(points, n, rng=rng)
    return Cloud(points=points[idx].astype(np.float32), raw_count=raw_count)


def transform_points(X_AB: RigidTransform, p_B: np.ndarray) -> np.ndarray:
    """(N, 3) points in B -> (N, 3) points in A."""
    R = X_AB.rotation().matrix().astype(np.float32)
    return p_B @ R.T + X_AB.translation().astype(np.float32)


@dc.dataclass(frozen=True)
class CloudSizes:
    """Fixed point counts of each cloud."""

    target: int = 512
    obstacles: int = 2048
    table: int = 256

    def __post_init__(self):
        for name in ("target", "obstacles", "table"):
            if getattr(self, name) <= 0:
                raise ValueError(f"CloudSizes.{name} must be > 0, got {self}")

    def as_tuple(self) -> tuple[int, int, int]:
        """Sizes in the order of ROLES."""
        return (self.target, self.obstacles, self.table)


def segment_clouds(
    *,
    depth: np.ndarray,
    labels: np.ndarray,
    label_roles: dict[int, str],
    rays_C: np.ndarray,
    X_WC: RigidTransform,
    X_WE: RigidTransform,
    sizes: CloudSizes,
    rng: np.random.Generator,
    roles: tuple[str, ...] = ROLES,
) -> SegmentedClouds:
    """Back-projects valid depth pixels and splits them by label role.

    Args:
        depth: (H, W) depth in metres; 0, inf or NaN means no return.
        labels: (H, W) integer render labels.
        label_roles: render label -> one of ROLES; other labels (robot, background)
            are dropped.
        rays_C: (H, W, 3) from CameraIntrinsics.rays_C().
        X_WC: the (believed) camera pose in the world.
        X_WE: the end-effector pose in the world.
        sizes: fixed output sizes.
        rng: generator for FPS starts and repeats.
        roles: the clouds to resample; always the target, whose cloud is the same
            whatever else is asked for (the random draws before its resampling
            are made for every role). The others are None when left out: a skill
            policy sees the target only, and the obstacles' FPS to 2048 points
            was most of this function's time.
    """
    if "target" not in roles or not set(roles) <= set(ROLES):
        raise ValueError(f"roles {roles} must name the target and only {ROLES}")
    if depth.shape != labels.shape or depth.shape != rays_C.shape[:2]:
        raise ValueError(
            f"depth {depth.shape}, labels {labels.shape} and rays {rays_C.shape[:2]}"
            " must have the same size"
        )
    valid = np.isfinite(depth) & (depth > 0)
    # Render label -> role index through a lookup table (labels are small ints).
    lut = np.full(max(max(label_roles, default=0), int(labels.max(initial=0))) + 1, -1)
    for label, role in label_roles.items():
        lut[label] = ROLES.index(role)
    role_of_pixel = lut[np.clip(labels, 0, None)]
    role_of_pixel[labels < 0] = -1
    clouds = {}
    for r, (role, n) in enumerate(zip(ROLES, sizes.as_tuple(), strict=True)):
        (index,) = np.nonzero((valid & (role_of_pixel == r)).reshape(-1))
        # FPS on a random subset of at most PRESAMPLE * n pixels: the same coverage
        # for a fraction of the cost on large clouds (the table).
        raw_count = int(len(index))
        if raw_count > PRESAMPLE * n:
            index = rng.choice(index, size=PRESAMPLE * n, replace=False)
        if role not in roles:
            continue
        p_C = rays_C.reshape(-1, 3)[index] * depth.reshape(-1)[index][:, None]
        clouds[role] = (transform_points(X_WC, p_C), raw_count)
    target_W = resample(
        clouds["target"][0], sizes.target, rng=rng, raw_count=clouds["target"][1]
    )
    target_E = Cloud(
        points=transform_points(X_WE.inverse(), target_W.points),
        raw_count=target_W.raw_count,
    )
    others = {}
    for role, n in (("obstacle", sizes.obstacles), ("table", sizes.table)):
        others[role] = (
            resample(clouds[role][0], n, rng=rng, raw_count=clouds[role][1])
            if role in roles
            else None
        )
    return SegmentedClouds(
        target_W=target_W,
        target_E=target_E,
        obstacles_W=others["obstacle"],
        table_W=others["table"],
    )
