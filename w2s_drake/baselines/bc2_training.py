"""Training the BC2 baselines' policies: the skills' behaviour cloning
(learning/bc_training.py, the same network, loss, trainer and checkpoint) on BC2
demonstrations (baselines/bc2_demos.py), with

- ``role: bc2`` in the checkpoint's config.yaml, so a BC2 policy is never loaded
  as a skill, nor a skill as a BC2 policy (skills/bc_policy.check_policy);
- for BC2-EE the skills' end-effector heads (a_t = X_EtEt+1), for BC2-joint the
  joint-delta head (``network.action: joint``, trained on the demos' joint deltas);
- the gripper head's label, the one positive step per demonstration, being the
  hand-over.
"""

import dataclasses as dc
from pathlib import Path

from w2s_drake.datasets.demo_dataset import DemoDataset
from w2s_drake.learning.bc_training import TrainConfig, train_preset, train_skill
from w2s_drake.learning.policy_network import policy_preset

# The BC2 methods and the action space each learns.
BC2_ACTIONS = {"bc2-ee": "ee", "bc2-joint": "joint"}


def bc2_preset(preset: str, method: str, **overrides) -> TrainConfig:
    """The skills' training preset (learning/bc_training.train_preset) for a BC2
    method ("bc2-ee", "bc2-joint"); ``overrides`` replace its fields."""
    if method not in BC2_ACTIONS:
        raise ValueError(f"unknown BC2 method {method!r}; known: {list(BC2_ACTIONS)}")
    network = dc.replace(policy_preset(preset), action=BC2_ACTIONS[method])
    return train_preset(preset, role="bc2", network=network, **overrides)


def check_bc2_demos(dirs: list[str]) -> None:
    """Raises ValueError unless every directory is a BC2 demonstration dataset
    (recorded from rollouts: ``w2s demos --task bc2``)."""
    for d in dirs:
        config = DemoDataset(Path(d)).manifest.get("config", {})
        if not config.get("rollouts"):
            raise ValueError(
                f"{d}: not BC2 demonstrations (record them with w2s demos --task bc2 "
                "--rollouts DIR)"
            )


def train_bc2(
    config: TrainConfig,
    out_dir: Path,
    *,
    resume: bool = False,
    progress: bool = True,
    sample_cache: str | None = "",
    prepare_workers: int = 1,
) -> dict:
    """Trains (or resumes) a BC2 policy on ``config.data``; returns the metrics
    (learning/bc_training.train_skill's, as are ``sample_cache``
    and ``prepare_workers``).

    Raises:
        ValueError: a dataset is not BC2 demonstrations, ``config`` is not a BC2
            policy's, or anything train_skill refuses.
    """
    if config.role != "bc2":
        raise ValueError(f"TrainConfig.role {config.role!r}: a BC2 policy is 'bc2'")
    check_bc2_demos([*config.data, *config.val_data])
    return train_skill(
        config,
        out_dir,
        resume=resume,
        progress=progress,
        sample_cache=sample_cache,
        prepare_workers=prepare_workers,
    )
