import math

import numpy as np
import pytest
import torch

from w2s_drake.learning.bc_loss import (
    GRIPPER_POINTS_E,
    BCLossConfig,
    bc_loss,
    point_matching_loss,
)
from w2s_drake.learning.rotation import (
    rotation_6d_to_matrix,
    transform_from_translation_6d,
)

torch.set_num_threads(1)


def _random_transforms(n: int, seed: int) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    return transform_from_translation_6d(
        0.01 * torch.randn(n, 3, generator=g, dtype=torch.float64),
        torch.randn(n, 6, generator=g, dtype=torch.float64),
    )


def test_zero_for_identical_transforms():
    X = _random_transforms(5, 0)
    assert torch.all(point_matching_loss(X, X.clone()) == 0)
    out = bc_loss(X, torch.full((5,), -20.0, dtype=X.dtype), X, torch.zeros(5))
    assert float(out["pose"]) == 0.0


def test_symmetric_and_positive():
    A, B = _random_transforms(7, 1), _random_transforms(7, 2)
    assert torch.allclose(point_matching_loss(A, B), point_matching_loss(B, A))
    assert torch.all(point_matching_loss(A, B) > 0)


def test_known_values():
    eye = torch.eye(4, dtype=torch.float64)
    shifted = eye.clone()
    shifted[:3, 3] = torch.tensor([0.01, -0.02, 0.0], dtype=torch.float64)
    # A pure translation moves every point by the same L1 distance.
    assert float(point_matching_loss(shifted, eye)) == pytest.approx(0.03)
    # A turn by theta about E's z moves a point at radius r by 2 r sin(theta / 2),
    # along a chord whose L1 length we compute per point.
    theta = 0.1
    turned = eye.clone()
    turned[:2, :2] = torch.tensor(
        [[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]]
    )
    p = np.array(GRIPPER_POINTS_E)
    R = turned[:3, :3].numpy()
    want = np.abs(p @ R.T - p).sum(-1).mean()
    assert float(point_matching_loss(turned, eye)) == pytest.approx(want)
    assert want > 0


def test_gradient_flows_to_translation_and_rotation():
    t = torch.zeros(4, 3, requires_grad=True)
    d6 = torch.tensor([[1.0, 0.2, 0.0, 0.1, 1.0, 0.3]] * 4, requires_grad=True)
    logit = torch.zeros(4, requires_grad=True)
    expert = _random_transforms(4, 3).float()
    out = bc_loss(
        transform_from_translation_6d(t, d6), logit, expert, torch.tensor([0, 0, 0, 1])
    )
    out["loss"].backward()
    for p in (t, d6, logit):
        assert p.grad is not None and torch.isfinite(p.grad).all()
        assert p.grad.abs().sum() > 0


def test_bce_weights_positives_and_beta_scales_it():
    X = torch.eye(4).expand(2, 4, 4)
    logits = torch.zeros(2)
    config = BCLossConfig(alpha=1.0, beta=1e-3, pos_weight=10.0)
    pos = bc_loss(X, logits, X, torch.ones(2), config=config)
    neg = bc_loss(X, logits, X, torch.zeros(2), config=config)
    assert float(neg["bce"]) == pytest.approx(math.log(2), rel=1e-6)
    assert float(pos["bce"]) == pytest.approx(10 * math.log(2), rel=1e-6)
    assert float(pos["loss"]) == pytest.approx(1e-3 * 10 * math.log(2), rel=1e-6)


def test_mask_leaves_out_padding():
    A, B = _random_transforms(3, 4), _random_transforms(3, 5)
    logits, labels = torch.zeros(3, dtype=A.dtype), torch.zeros(3)
    mask = torch.tensor([True, True, False])
    masked = bc_loss(A, logits, B, labels, mask)
    first_two = bc_loss(A[:2], logits[:2], B[:2], labels[:2])
    assert torch.allclose(masked["loss"], first_two["loss"])


def test_config_validation():
    with pytest.raises(ValueError, match="pos_weight"):
        BCLossConfig(pos_weight=0.0)


def test_rotation_matrix_used_by_loss_is_orthonormal():
    d6 = torch.tensor([[3.0, 0.0, 0.0, 1.0, 1.0, 0.0]])
    R = rotation_6d_to_matrix(d6)[0]
    assert torch.allclose(R @ R.T, torch.eye(3), atol=1e-6)
