"""Training the end-to-end baselines' policies (shared/paper/ supplementary §4.1):
the skills' behaviour cloning (learning/bc_training.py, the same network, loss,
trainer and checkpoint) on end-to-end demonstrations (baselines/e2e_demos.py),
with

- ``role: e2e`` in the checkpoint's config.yaml, so an end-to-end policy is never
  loaded as a skill or a BC2 policy, nor they as one (skills/bc_policy.check_policy);
- for BC-EE the skills' end-effector heads (a_t = X_EtEt+1), for BC-joint the
  joint-delta head (``network.action: joint``, trained on the demos' joint deltas);
- the gripper head's label the grasp's close, as the skills'.
"""

import dataclasses as dc
from pathlib import Path

from w2s_drake.datasets.demo_dataset import DemoDataset
from w2s_drake.learning.bc_training import TrainConfig, train_preset, train_skill
from w2s_drake.learning.policy_network import policy_preset

# The end-to-end methods and the action space each learns.
E2E_ACTIONS = {"bc-ee": "ee", "bc-joint": "joint"}


def e2e_preset(preset: str, method: str, **overrides) -> TrainConfig:
    """The skills' training preset (learning/bc_training.train_preset) for an
    end-to-end method ("bc-ee", "bc-joint"); ``overrides`` replace its fields."""
    if method not in E2E_ACTIONS:
        raise ValueError(
            f"unknown end-to-end method {method!r}; known: {list(E2E_ACTIONS)}"
        )
    network = dc.replace(policy_preset(preset), action=E2E_ACTIONS[method])
    return train_preset(preset, role="e2e", network=network, **overrides)


def check_e2e_demos(dirs: list[str]) -> None:
    """Raises ValueError unless every directory is an end-to-end demonstration
    dataset (``w2s demos --task e2e-grasp``) holding at least one demonstration."""
    if not dirs:
        raise ValueError("no end-to-end demonstration dataset given (--data DIR)")
    for d in dirs:
        dataset = DemoDataset(Path(d))
        if not dataset.manifest.get("config", {}).get("env_types"):
            raise ValueError(
                f"{d}: not end-to-end demonstrations (record them with w2s demos "
                "--task e2e-grasp)"
            )
        if len(dataset) == 0:
            raise ValueError(f"{d}: holds no demonstration yet")


def train_e2e(
    config: TrainConfig,
    out_dir: Path,
    *,
    resume: bool = False,
    progress: bool = True,
    sample_cache: str | None = "",
    prepare_workers: int = 1,
) -> dict:
    """Trains (or resumes) an end-to-end policy on ``config.data``; returns the
    metrics (learning/bc_training.train_skill's, as are ``sample_cache``
    and ``prepare_workers``).

    Raises:
        ValueError: a dataset is not end-to-end demonstrations or is empty,
            ``config`` is not an end-to-end policy's, or anything train_skill
            refuses.
    """
    if config.role != "e2e":
        raise ValueError(
            f"TrainConfig.role {config.role!r}: an end-to-end policy is 'e2e'"
        )
    check_e2e_demos(config.data)
    if config.val_data:
        check_e2e_demos(config.val_data)
    return train_skill(
        config,
        out_dir,
        resume=resume,
        progress=progress,
        sample_cache=sample_cache,
        prepare_workers=prepare_workers,
    )
