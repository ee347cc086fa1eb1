"""PointNet++ (Qi et al., 2017) for the skill policy: sampling indices and layers.

Sampling and grouping depend on the points only, never on the weights, so they are
computed once per sample in numpy (``compute_sampling``) and cached by the dataset;
the layers take the indices as inputs. Farthest point sampling is fpsample's exact FPS
from a fixed start (so the indices are a function of the cloud alone); the ball query
takes the first k points within the radius, padding with the first (PointNet++'s
convention).

Positions are in metres in the caller's frame; the layers see them divided by
``position_scale_m`` (absolute positions) or by the layer's radius (offsets inside a
group), so every input is of order 1.
"""

import dataclasses as dc

import fpsample
import numpy as np
import torch
from torch import nn


@dc.dataclass
class SetAbstractionConfig:
    """One Set Abstraction layer: FPS centres, ball-query groups, a shared MLP."""

    # Centres kept by farthest point sampling.
    centres: int = 128
    # Ball-query radius, m.
    radius_m: float = 0.03
    # Points per group (the k nearest within the radius).
    neighbours: int = 16
    # Widths of the shared MLP (its input width is implied).
    widths: list[int] = dc.field(default_factory=lambda: [32, 32, 64])

    def __post_init__(self):
        if self.centres < 1 or self.neighbours < 1:
            raise ValueError(
                f"SetAbstractionConfig: centres ({self.centres}) and neighbours "
                f"({self.neighbours}) must be >= 1"
            )
        if self.radius_m <= 0:
            raise ValueError(f"SetAbstractionConfig: radius_m {self.radius_m} <= 0")
        if not self.widths or min(self.widths) < 1:
            raise ValueError(f"SetAbstractionConfig: bad widths {self.widths}")


@dc.dataclass
class SamplingIndices:
    """FPS and grouping indices of one cloud (or a batch: extra leading axes).

    Shapes (K1, K2 the neighbours of each layer):
        centres1: (..., M1) int64, into the N input points.
        groups1: (..., M1, K1) int64, into the N input points.
        centres2: (..., M2) int64, into the M1 centres of layer 1.
        groups2: (..., M2, K2) int64, into the M1 centres of layer 1.
    """

    centres1: np.ndarray | torch.Tensor
    groups1: np.ndarray | torch.Tensor
    centres2: np.ndarray | torch.Tensor
    groups2: np.ndarray | torch.Tensor

    FIELDS = ("centres1", "groups1", "centres2", "groups2")

    def fields(self) -> tuple:
        """(centres1, groups1, centres2, groups2)."""
        return tuple(getattr(self, f) for f in self.FIELDS)

    def to_torch(self) -> "SamplingIndices":
        """The same indices as int64 tensors."""
        return SamplingIndices(
            *(
                torch.as_tensor(np.asarray(getattr(self, f)), dtype=torch.long)
                for f in self.FIELDS
            )
        )


def fps_indices(points: np.ndarray, n: int) -> np.ndarray:
    """Indices of n points by exact farthest point sampling, deterministically.

    fpsample's bucket FPS with ``start_idx=0`` starts from a point chosen by its own
    internal ordering (not index 0; measured on fpsample 1.0.2), then is exact FPS.
    A cloud of m <= n points gives every index, then repeats them in order (so the
    result is a function of the points alone).

    Shapes:
        points: (m, 3) -> (n,) int64.
    """
    m = len(points)
    if n < 1 or m < 1:
        raise ValueError(f"fps_indices: need n >= 1 and points, got n={n}, m={m}")
    if m <= n:
        return np.resize(np.arange(m, dtype=np.int64), n)
    idx = fpsample.bucket_fps_kdline_sampling(
        np.ascontiguousarray(points, dtype=np.float32), n, h=3, start_idx=0
    )
    return np.asarray(idx, dtype=np.int64)


def ball_query(points: np.ndarray, centres: np.ndarray, radius: float, k: int):
    """For each centre, the first k points (in index order) within ``radius``, as
    PointNet++'s ball query; the slots beyond the points in range repeat the first
    one (a centre that is one of the points always has itself in range).

    Shapes:
        points: (N, 3), centres: (M, 3) -> (M, k) int64 into points.
    """
    p = torch.from_numpy(np.ascontiguousarray(points, dtype=np.float32))
    c = torch.from_numpy(np.ascontiguousarray(centres, dtype=np.float32))
    n = len(p)
    # Points in range sort by their index, those out of range after all of them
    # (an integer top-k is much faster than sorting the distances).
    key = torch.arange(n, dtype=torch.int32).expand(len(c), n)
    key = torch.where(torch.cdist(c, p) <= radius, key, key + n)
    first = torch.topk(key, min(k, n), dim=1, largest=False, sorted=True).values
    first = torch.where(first >= n, first[:, :1], first) % n
    if first.shape[1] < k:
        first = torch.cat([first, first[:, :1].expand(-1, k - n)], dim=1)
    return first.numpy().astype(np.int64)


def compute_sampling(
    points: np.ndarray, sa1: SetAbstractionConfig, sa2: SetAbstractionConfig
) -> "SamplingIndices":
    """The FPS centres and ball-query groups of both Set Abstraction layers.

    Shapes:
        points: (N, 3) float, metres -> SamplingIndices without leading axes.
    """
    points = np.asarray(points, dtype=np.float32)
    centres1 = fps_indices(points, sa1.centres)
    p1 = points[centres1]
    groups1 = ball_query(points, p1, sa1.radius_m, sa1.neighbours)
    centres2 = fps_indices(p1, sa2.centres)
    groups2 = ball_query(p1, p1[centres2], sa2.radius_m, sa2.neighbours)
    return SamplingIndices(centres1, groups1, centres2, groups2)


def mlp(widths: list[int]) -> nn.Sequential:
    """Linear + ReLU layers of the given widths (input first), applied on the last
    axis; the last layer is followed by a ReLU too (PointNet's shared MLPs)."""
    layers: list[nn.Module] = []
    for w_in, w_out in zip(widths[:-1], widths[1:], strict=True):
        layers += [nn.Linear(w_in, w_out), nn.ReLU()]
    return nn.Sequential(*layers)


def _gather(x: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """x[b, idx[b, ...]] for each batch element: (B, N, C), (B, ...) -> (B, ..., C)."""
    batch = torch.arange(x.shape[0], device=x.device).view(-1, *[1] * (idx.dim() - 1))
    return x[batch, idx]


class SetAbstraction(nn.Module):
    """Groups points around FPS centres and max-pools a shared MLP over each group.

    The MLP sees each neighbour's features and its offset from the centre divided by
    the radius. Its first layer is linear, so it is applied once per point before
    grouping (W [x_j, (p_j - p_i) / r] = W [x_j, p_j / r] - W_p p_i / r): the same
    function, K times fewer multiplications in the widest layer.

    Shapes:
        x: (B, N, C) or None, pos: (B, N, 3) scaled positions, centres: (B, M),
        groups: (B, M, K) -> x_out: (B, M, widths[-1]), pos_out: (B, M, 3).
    """

    def __init__(self, in_features: int, config: SetAbstractionConfig, scale: float):
        super().__init__()
        self.radius = config.radius_m / scale
        self.first = nn.Linear(in_features + 3, config.widths[0])
        self.rest = mlp(list(config.widths))

    def forward(self, x, pos, centres, groups):
        pos_out = _gather(pos, centres)
        local = pos / self.radius
        per_point = self.first(local if x is None else torch.cat([x, local], -1))
        w_pos = self.first.weight[:, -3:]
        centre_term = (pos_out / self.radius) @ w_pos.T
        h = torch.relu(_gather(per_point, groups) - centre_term.unsqueeze(2))
        return self.rest(h).amax(dim=2), pos_out


class GlobalAbstraction(nn.Module):
    """PointNet over all points: a shared MLP on (features, position), max-pooled.

    Shapes:
        x: (B, M, C), pos: (B, M, 3) -> (B, widths[-1]).
    """

    def __init__(self, in_features: int, widths: list[int]):
        super().__init__()
        self.mlp = mlp([in_features + 3, *widths])

    def forward(self, x, pos):
        return self.mlp(torch.cat([x, pos], dim=-1)).amax(dim=1)


class PointNet2Encoder(nn.Module):
    """Two Set Abstraction layers and a global PointNet layer: a cloud to a vector.

    The global layer is a shared MLP over the SA2 points, max-pooled, then (if
    ``pooled_widths``) an MLP on the pooled vector: its width is paid once per cloud,
    not once per point.

    Shapes:
        points: (B, N, 3) metres; sampling: SamplingIndices with leading axis B
        -> (B, (pooled_widths or global_widths)[-1]).
    """

    def __init__(
        self,
        sa1: SetAbstractionConfig,
        sa2: SetAbstractionConfig,
        global_widths: list[int],
        position_scale_m: float,
        pooled_widths: list[int] | None = None,
    ):
        super().__init__()
        self.scale = position_scale_m
        self.sa1 = SetAbstraction(0, sa1, position_scale_m)
        self.sa2 = SetAbstraction(sa1.widths[-1], sa2, position_scale_m)
        self.global_layer = GlobalAbstraction(sa2.widths[-1], global_widths)
        self.pooled = mlp([global_widths[-1], *(pooled_widths or [])])

    def forward(self, points: torch.Tensor, sampling: SamplingIndices) -> torch.Tensor:
        pos = points / self.scale
        x1, pos1 = self.sa1(None, pos, sampling.centres1, sampling.groups1)
        x2, pos2 = self.sa2(x1, pos1, sampling.centres2, sampling.groups2)
        return self.pooled(self.global_layer(x2, pos2))
