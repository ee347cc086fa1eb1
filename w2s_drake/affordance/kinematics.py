"""The affordance model's robot keypoints in torch: the centres of mass of the 8
KEYPOINT_LINKS as functions of the 7 joint angles, so d score / d q is autograd's.

The chain is Franka's modified DH (robot/panda.py, the model file's source). What the
DH chain does not give, each keypoint body's pose in its DH frame and its centre of
mass, is read once from the shipped model through Drake (at q = 0, where both are
known), so the keypoints are those of the model file; the tests compare them with
Drake's forward kinematics at random configurations. Written by hand because no
maintained library gives batched, differentiable Panda FK in torch from our model.
"""

from __future__ import annotations

import numpy as np
import torch
from pydrake.multibody.plant import MultibodyPlant
from torch import nn

from w2s_drake.robot import panda


def _dh_transforms(q: torch.Tensor) -> list[torch.Tensor]:
    """X_0i (B, 4, 4) of DH frames 1..7 and the flange for joint angles (B, 7)."""
    B = q.shape[0]
    X = torch.eye(4, dtype=q.dtype).expand(B, 4, 4)
    frames = []
    zeros, ones = torch.zeros(B, dtype=q.dtype), torch.ones(B, dtype=q.dtype)
    for i, (a, d, alpha) in enumerate(panda.DH_PARAMETERS):
        theta = q[:, i] if i < 7 else zeros
        ct, st = torch.cos(theta), torch.sin(theta)
        ca, sa = float(np.cos(alpha)), float(np.sin(alpha))
        T = torch.stack(
            [
                torch.stack([ct, -st, zeros, a * ones], -1),
                torch.stack([st * ca, ct * ca, -sa * ones, -d * sa * ones], -1),
                torch.stack([st * sa, ct * sa, ca * ones, d * ca * ones], -1),
                torch.stack([zeros, zeros, zeros, ones], -1),
            ],
            -2,
        )
        X = X @ T
        frames.append(X)
    return frames


def _keypoints_in_dh_frames(dtype=np.float64) -> tuple[list[int], np.ndarray]:
    """For each keypoint link: its DH frame (0-based, 7 = flange) and its centre of
    mass in that frame, from the shipped model at q = 0."""
    plant = MultibodyPlant(0.0)
    model = panda.AddPanda(plant=plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    X_0i = [np.asarray(X) for X in panda.dh_forward_kinematics(np.zeros(7))]
    frames, p_Fc = [], []
    for name in panda.KEYPOINT_LINKS:
        body = plant.GetBodyByName(name, model.instance)
        frame = 7 if name == "panda_hand" else int(name.removeprefix("panda_link")) - 1
        X_WB = body.EvalPoseInWorld(context).GetAsMatrix4()
        p_Bc = body.default_com()
        p_Wc = X_WB[:3, :3] @ p_Bc + X_WB[:3, 3]
        X_F = X_0i[frame]
        frames.append(frame)
        p_Fc.append(X_F[:3, :3].T @ (p_Wc - X_F[:3, 3]))
    return frames, np.asarray(p_Fc, dtype=dtype)


class PandaKeypoints(nn.Module):
    """Joint angles to the 8 keypoints (link centres of mass) in the world frame.

    The robot base is at the world origin (the station's convention).

    Shapes:
        q: (B, 7) rad -> (B, 8, 3) m, differentiable in q.
    """

    def __init__(self):
        super().__init__()
        frames, p_Fc = _keypoints_in_dh_frames()
        self.frames = frames
        self.register_buffer("p_Fc", torch.as_tensor(p_Fc, dtype=torch.float32))

    def forward(self, q: torch.Tensor) -> torch.Tensor:
        if q.dim() != 2 or q.shape[1] != 7:
            raise ValueError(f"q must be (B, 7) joint angles, got {tuple(q.shape)}")
        X = _dh_transforms(q.to(self.p_Fc.dtype))
        R = torch.stack([X[f][:, :3, :3] for f in self.frames], 1)  # (B, 8, 3, 3)
        p = torch.stack([X[f][:, :3, 3] for f in self.frames], 1)  # (B, 8, 3)
        return p + (R @ self.p_Fc.unsqueeze(-1)).squeeze(-1)
