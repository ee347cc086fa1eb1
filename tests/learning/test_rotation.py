import numpy as np
import pytest
import torch
from pydrake.math import RollPitchYaw, RotationMatrix

from w2s_drake.learning.rotation import (
    IDENTITY_6D,
    matrix_to_rotation_6d,
    rotation_6d_to_matrix,
    transform_from_translation_6d,
)

torch.set_num_threads(1)


def _random_rotations(n: int, seed: int = 0) -> torch.Tensor:
    rng = np.random.default_rng(seed)
    mats = [
        RotationMatrix(RollPitchYaw(rng.uniform(-np.pi, np.pi, 3))).matrix()
        for _ in range(n)
    ]
    return torch.tensor(np.stack(mats))


def test_identity():
    R = rotation_6d_to_matrix(torch.tensor(IDENTITY_6D))
    assert torch.allclose(R, torch.eye(3))


def test_any_6d_gives_a_rotation():
    g = torch.Generator().manual_seed(0)
    d6 = torch.randn(100, 6, generator=g, dtype=torch.float64) * 3
    R = rotation_6d_to_matrix(d6)
    eye = torch.eye(3, dtype=torch.float64).expand(100, 3, 3)
    assert torch.allclose(R.transpose(-1, -2) @ R, eye, atol=1e-12)
    assert torch.allclose(torch.linalg.det(R), torch.ones(100, dtype=torch.float64))


def test_round_trip_and_gram_schmidt():
    R = _random_rotations(20)
    d6 = matrix_to_rotation_6d(R)
    assert d6.shape == (20, 6)
    assert torch.allclose(rotation_6d_to_matrix(d6), R, atol=1e-12)
    # Scaling the first column and adding some of it to the second changes nothing.
    skewed = torch.cat([2.5 * d6[:, :3], d6[:, 3:] + 0.7 * d6[:, :3]], dim=-1)
    assert torch.allclose(rotation_6d_to_matrix(skewed), R, atol=1e-12)
    # The first column is a1's direction.
    assert torch.allclose(rotation_6d_to_matrix(skewed)[:, :, 0], R[:, :, 0])


def test_differentiable():
    g = torch.Generator().manual_seed(1)
    d6 = torch.randn(3, 6, generator=g, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(rotation_6d_to_matrix, (d6,))


def test_transform_from_translation_6d():
    t = torch.tensor([[0.1, -0.2, 0.3]])
    X = transform_from_translation_6d(t, torch.tensor([IDENTITY_6D]))
    want = torch.eye(4)
    want[:3, 3] = t[0]
    assert X.shape == (1, 4, 4)
    assert torch.allclose(X[0], want)


def test_bad_shape_is_refused():
    with pytest.raises(ValueError, match="last axis must be 6"):
        rotation_6d_to_matrix(torch.zeros(4, 5))


def test_numpy_twin_matches():
    from w2s_drake.skills.bc_policy import rotation_matrix_from_6d

    g = torch.Generator().manual_seed(2)
    d6 = torch.randn(5, 6, generator=g, dtype=torch.float64)
    for row, R in zip(d6, rotation_6d_to_matrix(d6), strict=True):
        assert np.allclose(rotation_matrix_from_6d(row.numpy()), R.numpy())
