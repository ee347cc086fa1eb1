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

import functools

import numpy as np
import torch
from pydrake.multibody.plant import MultibodyPlant
from torch import nn

from w2s_drake.robot import panda


@functools.lru_cache(maxsize=4)
def _dh_constants(dtype) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The modified-DH transform of every frame as C0 + cos(theta) Cc + sin(theta) Cs,
    (8, 4, 4) each: the joint angle enters only through its cosine and sine."""
    C0, Cc, Cs = (np.zeros((8, 4, 4)) for _ in range(3))
    for i, (a, d, alpha) in enumerate(panda.DH_PARAMETERS):
        ca, sa = np.cos(alpha), np.sin(alpha)
        C0[i] = [[0, 0, 0, a], [0, 0, -sa, -d * sa], [0, 0, ca, d * ca], [0, 0, 0, 1]]
        Cc[i, 0, 0], Cc[i, 1, 1], Cc[i, 2, 1] = 1, ca, sa
        Cs[i, 0, 1], Cs[i, 1, 0], Cs[i, 2, 0] = -1, ca, sa
    return tuple(torch.as_tensor(C, dtype=dtype) for C in (C0, Cc, Cs))


def _dh_transforms(q: torch.Tensor) -> list[torch.Tensor]:
    """X_0i (B, 4, 4) of DH frames 1..7 and the flange for joint angles (B, 7).

    All eight link transforms are built in one batched expression and chained by
    matrix products: the cost of scoring a few configurations is the number of torch
    operations, not their size."""
    C0, Cc, Cs = _dh_constants(q.dtype)
    theta = torch.cat([q, q.new_zeros(q.shape[0], 1)], 1)[..., None, None]
    T = C0 + torch.cos(theta) * Cc + torch.sin(theta) * Cs  # (B, 8, 4, 4)
    frames = [T[:, 0]]
    for i in range(1, 8):
        frames.append(frames[-1] @ T[:, i])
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
