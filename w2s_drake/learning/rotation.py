"""The continuous 6-D rotation representation (Zhou et al., CVPR 2019), in torch.

A rotation matrix R = [b1 b2 b3] (columns) is represented by its first two columns
(b1, b2) flattened as ``[b1x, b1y, b1z, b2x, b2y, b2z]``. Mapping any 6-vector back
is Gram-Schmidt: b1 = a1 / |a1|, b2 = normalise(a2 - (b1 . a2) b1), b3 = b1 x b2,
which is differentiable everywhere except where a1 = 0 or a2 is parallel to a1 (a
small epsilon keeps the gradient finite there).
"""

from __future__ import annotations

import torch

# Identity rotation in the 6-D representation.
IDENTITY_6D = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0)


def rotation_6d_to_matrix(d6: torch.Tensor, eps: float = 1e-8) -> torch.Tensor:
    """Rotation matrices from 6-D representations, by Gram-Schmidt.

    Args:
        d6: any 6-vectors (not necessarily normalised or orthogonal halves).
        eps: floor on the norms, for a finite gradient at degenerate inputs.

    Shapes:
        d6: (..., 6) -> (..., 3, 3), columns b1, b2, b3.
    """
    if d6.shape[-1] != 6:
        raise ValueError(f"rotation_6d_to_matrix: last axis must be 6, got {d6.shape}")
    a1, a2 = d6[..., :3], d6[..., 3:]
    b1 = a1 / a1.norm(dim=-1, keepdim=True).clamp_min(eps)
    u2 = a2 - (b1 * a2).sum(dim=-1, keepdim=True) * b1
    b2 = u2 / u2.norm(dim=-1, keepdim=True).clamp_min(eps)
    b3 = torch.linalg.cross(b1, b2, dim=-1)
    return torch.stack([b1, b2, b3], dim=-1)


def matrix_to_rotation_6d(R: torch.Tensor) -> torch.Tensor:
    """The 6-D representation of rotation matrices: their first two columns.

    Shapes:
        R: (..., 3, 3) -> (..., 6).
    """
    return torch.cat([R[..., :, 0], R[..., :, 1]], dim=-1)


def transform_from_translation_6d(
    translation: torch.Tensor, d6: torch.Tensor
) -> torch.Tensor:
    """Homogeneous transforms [R t; 0 1] from translations and 6-D rotations.

    Shapes:
        translation: (..., 3), d6: (..., 6) -> (..., 4, 4).
    """
    R = rotation_6d_to_matrix(d6)
    top = torch.cat([R, translation.unsqueeze(-1)], dim=-1)
    bottom = torch.zeros_like(top[..., :1, :])
    bottom[..., 0, 3] = 1.0
    return torch.cat([top, bottom], dim=-2)
