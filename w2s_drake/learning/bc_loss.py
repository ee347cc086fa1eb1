"""The behaviour-cloning loss (paper supplementary §1.2, equations 1 and 2).

Loss_BC = alpha * Loss_pose(a, a*) + beta * BCE(g, g*), with Loss_pose the mean over
gripper points x of ||a(x) - a*(x)||_1 (metres): translation and rotation errors in one
unit, a rotation error weighted by how far it moves the fingers. The BCE weighs the
rare positive (the one step per episode where the gripper acts) by ``pos_weight``.

A joint-space policy (BC2-joint) has Loss_pose replaced by the mean over the 7
joints of |dq - dq*| (rad), its gripper label being the hand-over (``joint_bc_loss``).
"""

import dataclasses as dc

import torch
from torch.nn import functional

# Points on the Panda hand in the TCP frame E, m: the TCP, both fingertips (fingers
# open along y at +-0.04, tips 9 mm beyond the TCP), both finger roots and the palm
# centre (45 mm behind the TCP). Rotations about the TCP move these by their lever.
GRIPPER_POINTS_E = (
    (0.0, 0.0, 0.0),
    (0.0, 0.04, 0.009),
    (0.0, -0.04, 0.009),
    (0.0, 0.04, -0.045),
    (0.0, -0.04, -0.045),
    (0.0, 0.0, -0.045),
)


@dc.dataclass
class BCLossConfig:
    """Weights of the behaviour-cloning loss."""

    # Weight of the point-matching pose loss.
    alpha: float = 1.0
    # Weight of the gripper BCE.
    beta: float = 1e-3
    # Weight of the positive gripper label in the BCE.
    pos_weight: float = 10.0

    def __post_init__(self):
        if self.alpha < 0 or self.beta < 0 or self.pos_weight <= 0:
            raise ValueError(
                f"BCLossConfig: weights must be >= 0 (pos_weight > 0): {self}"
            )


def gripper_points(dtype=torch.float32, device=None) -> torch.Tensor:
    """GRIPPER_POINTS_E as a tensor: (P, 3)."""
    return torch.tensor(GRIPPER_POINTS_E, dtype=dtype, device=device)


def point_matching_loss(
    X_1: torch.Tensor,
    X_2: torch.Tensor,
    points: torch.Tensor | None = None,
) -> torch.Tensor:
    """Per-transform mean over points x of ||X_1 x - X_2 x||_1 (equation 1).

    Zero iff the transforms agree on the points, symmetric in its arguments.

    Shapes:
        X_1, X_2: (..., 4, 4); points: (P, 3), default the gripper points -> (...).
    """
    if points is None:
        points = gripper_points(X_1.dtype, X_1.device)
    diff_R = X_1[..., :3, :3] - X_2[..., :3, :3]
    diff_t = X_1[..., :3, 3] - X_2[..., :3, 3]
    # (X_1 - X_2) x for every point: (..., P, 3)
    moved = torch.einsum("...ij,pj->...pi", diff_R, points) + diff_t.unsqueeze(-2)
    return moved.abs().sum(-1).mean(-1)


def bc_loss(
    X_pred: torch.Tensor,
    gripper_logit: torch.Tensor,
    X_expert: torch.Tensor,
    gripper_label: torch.Tensor,
    mask: torch.Tensor | None = None,
    config: BCLossConfig | None = None,
) -> dict[str, torch.Tensor]:
    """Equation 2 averaged over the (masked-in) steps.

    Args:
        X_pred, X_expert: predicted and expert relative transforms a_t (metres).
        gripper_logit, gripper_label: the gripper action logit and its 0/1 label.
        mask: steps that count (padding excluded); all by default.

    Shapes:
        X_pred, X_expert: (..., 4, 4); gripper_logit, gripper_label, mask: (...)
        -> {"loss", "pose", "bce"}: scalars (pose in metres).
    """
    config = config or BCLossConfig()
    weight, count = _step_weights(gripper_logit, mask)
    pose = (point_matching_loss(X_pred, X_expert) * weight).sum() / count
    bce = _masked_bce(gripper_logit, gripper_label, weight, count, config)
    return {"loss": config.alpha * pose + config.beta * bce, "pose": pose, "bce": bce}


def joint_bc_loss(
    dq_pred: torch.Tensor,
    logit: torch.Tensor,
    dq_expert: torch.Tensor,
    label: torch.Tensor,
    mask: torch.Tensor | None = None,
    config: BCLossConfig | None = None,
) -> dict[str, torch.Tensor]:
    """Equation 2 of a joint-space policy: alpha * mean_j |dq_j - dq*_j| (rad) +
    beta * BCE(logit, label), averaged over the (masked-in) steps.

    Shapes:
        dq_pred, dq_expert: (..., 7); logit, label, mask: (...)
        -> {"loss", "joint", "bce"}: scalars (joint in rad).
    """
    config = config or BCLossConfig()
    weight, count = _step_weights(logit, mask)
    joint = ((dq_pred - dq_expert).abs().mean(-1) * weight).sum() / count
    bce = _masked_bce(logit, label, weight, count, config)
    return {
        "loss": config.alpha * joint + config.beta * bce,
        "joint": joint,
        "bce": bce,
    }


def _step_weights(
    logit: torch.Tensor, mask: torch.Tensor | None
) -> tuple[torch.Tensor, torch.Tensor]:
    """The steps' 0/1 weights (all steps without a mask) and their count (>= 1)."""
    if mask is None:
        mask = torch.ones_like(logit, dtype=torch.bool)
    weight = mask.to(logit.dtype)
    return weight, weight.sum().clamp_min(1.0)


def _masked_bce(
    logit: torch.Tensor,
    label: torch.Tensor,
    weight: torch.Tensor,
    count: torch.Tensor,
    config: BCLossConfig,
) -> torch.Tensor:
    """The gripper (or hand-over) BCE with the positive steps weighted
    ``config.pos_weight`` times, averaged over the weighted steps."""
    bce_steps = functional.binary_cross_entropy_with_logits(
        logit,
        label.to(logit.dtype),
        pos_weight=torch.tensor(
            config.pos_weight, dtype=logit.dtype, device=logit.device
        ),
        reduction="none",
    )
    return (bce_steps * weight).sum() / count
