"""The learnt policy in the station diagram, through the shared skill execution."""

import numpy as np
import pytest
import torch

from w2s_drake.datasets.episode import EpisodeSpec
from w2s_drake.learning.bc_training import train_preset, train_skill
from w2s_drake.oracles.episode_setup import RolloutConfig
from w2s_drake.oracles.grasp_episode import _grasp_setup
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.skills.bc_policy import BCSkillPolicy
from w2s_drake.skills.benchmarks import synthetic_approach_episode
from w2s_drake.skills.skill_episode import execute_skill_episode
from w2s_drake.skills.skill_execution import ExecutionConfig

torch.set_num_threads(1)


@pytest.mark.slow
def test_bc_policy_runs_in_the_station_and_each_episode_starts_fresh(tmp_path):
    rng = np.random.default_rng(0)
    records = [synthetic_approach_episode(rng, steps=6, index=i) for i in range(3)]
    config = train_preset("cpu", epochs=1, val_fraction=0.0)
    train_skill(config, tmp_path, records=records, progress=False)
    policy = BCSkillPolicy(tmp_path)
    # Plumbing, not quality: keep the gripper shut off so the skill runs to max_steps.
    with torch.no_grad():
        policy.network.gripper_head.bias.fill_(-20.0)
    execution = ExecutionConfig(task="grasp", max_steps=15)
    spec = EpisodeSpec(task="grasp", index=0, seed=11)
    setup = _grasp_setup(
        np.random.default_rng([spec.seed, 0xD3]),
        spec,
        RolloutConfig(),
        DecompositionConfig(),
    )
    scene, instance, _, q0 = setup

    def episode():
        return execute_skill_episode(
            spec=spec,
            scene=scene,
            q0=q0,
            policy=policy,
            object_source=instance.source,
            timings={},
            execution=execution,
        )

    first, second = episode(), episode()
    assert first.num_steps == 15 and first.failure_reason
    assert np.isfinite(first.actions).all() and np.isfinite(first.q).all()
    # The executor moved the arm with the policy's actions.
    assert np.linalg.norm(first.X_WE[-1, :3, 3] - first.X_WE[0, :3, 3]) > 1e-3
    # The LSTM state lives in the executor's Context: a new episode starts from the
    # initial memory, so the same episode repeats exactly.
    assert second.num_steps == first.num_steps
    assert np.allclose(second.actions, first.actions)
