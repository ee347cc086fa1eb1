"""BCSkillPolicy: a trained skill-policy checkpoint as a SkillPolicy.

Each step: the target cloud in E_t is resampled to the network's N points by FPS
(bc_dataset.step_cloud, exactly as in training), its sampling indices are computed,
and the network steps its LSTM once. The action is the predicted a_t = X_EtEt+1
(translation de-normalised to metres, rotation from the 6-D output by Gram-Schmidt in
float64) and the gripper logit.

A step whose cloud is empty (the camera saw nothing: raw count 0 or no points) is
documented behaviour, not an error: the network gets its learnt "nothing seen" input,
as it did for such steps in training, and the LSTM still steps; so the action and the
logit come from the memory of what was seen before.

The memory is the LSTM state as a pair of (1, H) float32 numpy arrays; nothing about
an episode is kept on the policy, so the executor's Context owns it.

A joint-space network (``action: joint``, the BC2-joint baseline) acts with a (7,)
array of joint deltas, rad, instead of a_t; its logit is the hand-over.
"""

from pathlib import Path

import numpy as np
import torch
from pydrake.math import RigidTransform, RotationMatrix

from w2s_drake.learning import checkpoint as ckpt
from w2s_drake.learning.bc_dataset import ActionNormalisation, step_cloud
from w2s_drake.learning.bc_training import TrainConfig
from w2s_drake.learning.pointnet2 import compute_sampling
from w2s_drake.learning.policy_network import PolicyNetwork
from w2s_drake.skills.skill_execution import Observation


class BCSkillPolicy:
    """A SkillPolicy from a checkpoint directory (bc_checkpoint.py).

    Args:
        checkpoint_dir: written by ``train_skill``.
        weights: "best" (lowest validation loss, default) or "last".
        num_threads: torch threads to set (None: leave torch's setting).
        gripper_logit_offset: lowers the gripper logit by this much, so the skill
            acts with the gripper later (None: the checkpoint's gripper.json, else 0).
    """

    def __init__(
        self,
        checkpoint_dir: Path,
        *,
        weights: str = "best",
        num_threads: int | None = None,
        gripper_logit_offset: float | None = None,
    ):
        if weights not in ("best", "last"):
            raise ValueError(f"weights must be 'best' or 'last', got {weights!r}")
        self.checkpoint_dir = Path(checkpoint_dir)
        self.train_config = ckpt.load_config(self.checkpoint_dir, TrainConfig)
        self.task = self.train_config.task
        self.role = self.train_config.role
        self.normalisation = ActionNormalisation(
            **ckpt.load_normalisation(self.checkpoint_dir)
        )
        self.network = PolicyNetwork(self.train_config.network)
        if gripper_logit_offset is None:
            gripper_logit_offset = ckpt.gripper_logit_offset(self.checkpoint_dir)
        if not np.isfinite(gripper_logit_offset):
            raise ValueError(
                f"gripper_logit_offset must be finite, got {gripper_logit_offset!r}"
            )
        self.gripper_logit_offset = float(gripper_logit_offset)
        name = ckpt.BEST_WEIGHTS if weights == "best" else ckpt.WEIGHTS
        self.weights_metadata = ckpt.load_weights(
            self.checkpoint_dir / name, self.network
        )
        self.network.eval()
        self._mean = np.array(self.normalisation.translation_mean)
        self._std = np.array(self.normalisation.translation_std)
        self._joint_mean = np.array(self.normalisation.joint_mean)
        self._joint_std = np.array(self.normalisation.joint_std)
        if self.config.action == "joint" and len(self._joint_std) != 7:
            raise ckpt.CheckpointError(
                f"{checkpoint_dir}: a joint-space policy without joint statistics in "
                f"{ckpt.NORMALISATION}"
            )
        if num_threads is not None:
            torch.set_num_threads(num_threads)

    @property
    def config(self):
        return self.train_config.network

    def initial_memory(self) -> tuple[np.ndarray, np.ndarray]:
        """Zero LSTM state (h, c), each (1, H) float32."""
        h = np.zeros((1, self.config.hidden), np.float32)
        return h, h.copy()

    def act(
        self, obs: Observation, memory: tuple[np.ndarray, np.ndarray]
    ) -> tuple[RigidTransform, float, tuple[np.ndarray, np.ndarray]]:
        """One step: (a_t = X_EtEt+1, gripper logit, next LSTM state); a
        joint-space network's a_t is a (7,) array of joint deltas, rad."""
        points, empty = step_cloud(
            obs.target_cloud_E, obs.target_raw_count, self.config.num_points
        )
        sampling = compute_sampling(points, self.config.sa1, self.config.sa2)
        sampling = type(sampling)(
            *(torch.from_numpy(x)[None, None] for x in sampling.fields())
        )
        with torch.inference_mode():
            state = tuple(torch.from_numpy(np.asarray(m)) for m in memory)
            out, (h, c) = self.network(
                torch.from_numpy(points)[None, None],
                torch.tensor([[empty]]),
                sampling,
                state,
            )
        logit = float(out["gripper_logit"][0, 0]) - self.gripper_logit_offset
        memory = (h.numpy().copy(), c.numpy().copy())
        if self.config.action == "joint":
            dq = out["joint_delta"][0, 0].numpy().astype(float)
            return self._joint_mean + self._joint_std * dq, logit, memory
        # float64 numpy from here: the same maps as denormalise and
        # rotation_6d_to_matrix, without their per-call tensor overhead.
        t = self._mean + self._std * out["translation"][0, 0].numpy().astype(float)
        R = rotation_matrix_from_6d(out["rotation_6d"][0, 0].numpy().astype(float))
        return RigidTransform(RotationMatrix(R), t), logit, memory


def check_policy(
    checkpoint_dir: Path,
    *,
    task: str | None,
    weights: str = "best",
    gripper_logit_offset: float | None = None,
    role: str = "skill",
    action: str | None = None,
) -> BCSkillPolicy:
    """Loads the checkpoint as a policy and checks it can act as a ``task`` skill
    (None: as the skill its config.yaml names).

    Checks what BCSkillPolicy loads (config.yaml, normalisation.json, the weights
    against the network config.yaml describes, gripper.json), that the checkpoint is
    a ``task`` skill, and that one step on an empty cloud gives a finite action and
    logit (``gripper_logit_offset`` as BCSkillPolicy's). Evaluators call it before
    running any episode, so a broken checkpoint is never measured as a 0 % skill.

    Raises:
        CheckpointError: one line naming the file or the setting that is wrong.
    """
    policy = BCSkillPolicy(
        Path(checkpoint_dir),
        weights=weights,
        num_threads=None,
        gripper_logit_offset=gripper_logit_offset,
    )
    if task is not None and policy.task != task:
        raise ckpt.CheckpointError(
            f"{checkpoint_dir}: is a {policy.task} skill (config.yaml task), not {task}"
        )
    if policy.role != role:
        raise ckpt.CheckpointError(
            f"{checkpoint_dir}: is a {policy.role} policy (config.yaml role), "
            f"not {role}"
        )
    if action is not None and policy.config.action != action:
        raise ckpt.CheckpointError(
            f"{checkpoint_dir}: acts in {policy.config.action} space (config.yaml "
            f"network.action), not {action}"
        )
    obs = Observation(
        target_cloud_E=np.zeros((0, 3), np.float32),
        target_raw_count=0,
        X_WE=RigidTransform(),
        step=0,
    )
    action, logit, _ = policy.act(obs, policy.initial_memory())
    if isinstance(action, RigidTransform):
        action = action.GetAsMatrix4()
    if not (np.isfinite(action).all() and np.isfinite(logit)):
        raise ckpt.CheckpointError(
            f"{checkpoint_dir}: the {weights} weights give a non-finite action "
            "(NaN or infinite weights?)"
        )
    return policy


def rotation_matrix_from_6d(d6: np.ndarray) -> np.ndarray:
    """rotation_6d_to_matrix of one float64 6-vector, in numpy: (6,) -> (3, 3)."""
    b1 = d6[:3] / max(np.linalg.norm(d6[:3]), 1e-8)
    u2 = d6[3:] - (b1 @ d6[3:]) * b1
    b2 = u2 / max(np.linalg.norm(u2), 1e-8)
    return np.stack([b1, b2, np.cross(b1, b2)], axis=-1)
