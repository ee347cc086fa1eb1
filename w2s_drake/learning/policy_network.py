"""The skill policy network: PointNet++ -> LSTM cell -> translation, rotation and
gripper heads (paper supplementary §1.3), and its two presets.

Input at each step: the target cloud in the end-effector frame E_t (metres, not
centred: where the object is relative to the gripper is what the policy needs) and a
flag saying the camera saw nothing. When the flag is set the encoder's output is
replaced by a learnt "nothing seen" vector, so the LSTM still steps. Outputs: the
translation of a_t = X_EtEt+1 in normalised units (``ActionNormalisation`` turns it
into metres), a 6-D rotation (rotation.py) and the gripper logit.

With ``action: joint`` (the BC2-joint baseline, baselines/bc2_policy.py) the
translation and rotation heads are replaced by one head of 7 joint deltas in
normalised units (``ActionNormalisation`` turns them into radians); the gripper
head is then the hand-over logit.
"""

import dataclasses as dc

import torch
from torch import nn

from w2s_drake.learning.pointnet2 import (
    PointNet2Encoder,
    SamplingIndices,
    SetAbstractionConfig,
)
from w2s_drake.learning.rotation import IDENTITY_6D

PRESET_NAMES = ("cpu", "paper")
# What the network's action is: the end-effector pose delta a_t = X_EtEt+1, or the
# arm's joint deltas (rad).
ACTIONS = ("ee", "joint")


@dc.dataclass
class PolicyNetworkConfig:
    """Sizes of the policy network. Round-trips through YAML (yaml_dump_typed)."""

    # Preset this config came from ("cpu", "paper" or "custom").
    preset: str = "cpu"
    # Points of the target cloud the network sees (FPS from the camera's cloud).
    num_points: int = 256
    sa1: SetAbstractionConfig = dc.field(
        default_factory=lambda: SetAbstractionConfig(128, 0.03, 16, [32, 32, 64])
    )
    sa2: SetAbstractionConfig = dc.field(
        default_factory=lambda: SetAbstractionConfig(32, 0.08, 16, [64, 64, 128])
    )
    # Widths of the global PointNet layer's shared MLP (max-pooled after), then of
    # the MLP on the pooled vector (may be empty); the last is the feature size (512).
    global_widths: list[int] = dc.field(default_factory=lambda: [128, 512])
    pooled_widths: list[int] = dc.field(default_factory=list)
    # LSTM cell hidden size.
    hidden: int = 128
    # Positions are divided by this before the network, m.
    position_scale_m: float = 0.1
    # The action head: "ee" (translation and 6-D rotation of a_t) or "joint" (7
    # joint deltas).
    action: str = "ee"

    def __post_init__(self):
        if self.action not in ACTIONS:
            raise ValueError(
                f"PolicyNetworkConfig.action {self.action!r} not in {ACTIONS}"
            )
        if self.preset not in (*PRESET_NAMES, "custom"):
            raise ValueError(f"PolicyNetworkConfig.preset {self.preset!r} unknown")
        if self.sa1.centres > self.num_points:
            raise ValueError(
                f"PolicyNetworkConfig: sa1.centres {self.sa1.centres} > num_points "
                f"{self.num_points}"
            )
        if self.sa2.centres > self.sa1.centres:
            raise ValueError(
                f"PolicyNetworkConfig: sa2.centres {self.sa2.centres} > sa1.centres "
                f"{self.sa1.centres}"
            )
        if not self.global_widths or self.hidden < 1:
            raise ValueError(
                f"PolicyNetworkConfig: bad global_widths {self.global_widths} or "
                f"hidden {self.hidden}"
            )
        if self.position_scale_m <= 0:
            raise ValueError(f"position_scale_m {self.position_scale_m} <= 0")

    @property
    def feature_dim(self) -> int:
        return (self.pooled_widths or self.global_widths)[-1]


def policy_preset(name: str) -> PolicyNetworkConfig:
    """The ``cpu`` (default) or ``paper`` network sizes.

    ``paper``: the seed's sizes, ~1024 points, ~2M trainable parameters, for a GPU.
    ``cpu``: 256 points and narrow Set Abstraction MLPs, for a ~1 ms step on one core;
    the 512-d feature and the 128-d LSTM are the paper's.
    """
    if name == "cpu":
        return PolicyNetworkConfig()
    if name == "paper":
        return PolicyNetworkConfig(
            preset="paper",
            num_points=1024,
            sa1=SetAbstractionConfig(512, 0.02, 16, [64, 64, 128]),
            sa2=SetAbstractionConfig(128, 0.05, 16, [128, 128, 256]),
            global_widths=[384, 768],
            pooled_widths=[1024, 512],
            hidden=128,
        )
    raise ValueError(f"unknown preset {name!r}; known: {PRESET_NAMES}")


def count_parameters(module: nn.Module) -> int:
    """Trainable parameters."""
    return sum(p.numel() for p in module.parameters() if p.requires_grad)


class PolicyNetwork(nn.Module):
    """PointNet++ encoder, LSTM cell and linear heads.

    The LSTM state is an argument and a result, never an attribute, so one network
    serves any number of episodes (the executor keeps the state in its Context).

    Shapes (B batch, L steps, N points, H hidden):
        points: (B, L, N, 3) metres in E_t; empty: (B, L) bool; sampling: indices
        with leading axes (B, L); state: ((B, H), (B, H)) or None (zeros)
        -> {"translation": (B, L, 3) normalised, "rotation_6d": (B, L, 6),
        "gripper_logit": (B, L)}, state; with ``action: joint``
        {"joint_delta": (B, L, 7) normalised, "gripper_logit": (B, L)}, state.
    """

    def __init__(self, config: PolicyNetworkConfig):
        super().__init__()
        self.config = config
        self.encoder = PointNet2Encoder(
            config.sa1,
            config.sa2,
            config.global_widths,
            config.position_scale_m,
            config.pooled_widths,
        )
        self.empty_feature = nn.Parameter(torch.zeros(config.feature_dim))
        self.lstm = nn.LSTMCell(config.feature_dim, config.hidden)
        if config.action == "joint":
            self.joint_head = nn.Linear(config.hidden, 7)
        else:
            self.translation_head = nn.Linear(config.hidden, 3)
            self.rotation_head = nn.Linear(config.hidden, 6)
            # Start near the identity rotation: small weights, identity bias.
            with torch.no_grad():
                self.rotation_head.weight.mul_(0.1)
                self.rotation_head.bias.copy_(torch.tensor(IDENTITY_6D))
        self.gripper_head = nn.Linear(config.hidden, 1)

    def initial_state(self, batch: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Zero LSTM state on the network's device: ((B, H), (B, H))."""
        h = self.empty_feature.new_zeros(batch, self.config.hidden)
        return h, h.clone()

    def forward(self, points, empty, sampling: SamplingIndices, state=None, valid=None):
        """One LSTM step per time step; ``valid`` (B, L) bool, optional, marks the
        steps worth encoding (padding is skipped and gets the "nothing seen" input)."""
        B, L, N = points.shape[:3]
        flat_valid = None if valid is None else valid.reshape(B * L)

        def flat(x):
            x = x.reshape(B * L, *x.shape[2:])
            return x if flat_valid is None else x[flat_valid]

        encoded = self.encoder(
            flat(points), SamplingIndices(*map(flat, sampling.fields()))
        )
        features = self.empty_feature.expand(B * L, -1)
        if flat_valid is None:
            features = torch.where(empty.reshape(B * L, 1), features, encoded)
        else:
            seen = flat_valid & ~empty.reshape(B * L)
            features = features.masked_scatter(
                seen.unsqueeze(1), encoded[~empty.reshape(B * L)[flat_valid]]
            )
        features = features.reshape(B, L, -1)
        h, c = self.initial_state(B) if state is None else state
        hidden = []
        for t in range(L):
            h, c = self.lstm(features[:, t], (h, c))
            hidden.append(h)
        out = torch.stack(hidden, dim=1)
        logit = self.gripper_head(out).squeeze(-1)
        if self.config.action == "joint":
            return {"joint_delta": self.joint_head(out), "gripper_logit": logit}, (h, c)
        return {
            "translation": self.translation_head(out),
            "rotation_6d": self.rotation_head(out),
            "gripper_logit": logit,
        }, (h, c)
