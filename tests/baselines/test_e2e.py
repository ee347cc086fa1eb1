"""The end-to-end BC baselines: the demonstration run's scenes by env type, the
training's refusals and checkpoint role, the pipeline's end-to-end episode, the
registry and CLI entries, and (slow) the chain from demonstrations in generated
clutter to a trained policy to an evaluated episode."""

import dataclasses as dc

import numpy as np
import pytest
from w2s_test_affordance import obj

from w2s_drake.baselines.e2e_training import e2e_preset, train_e2e
from w2s_drake.cli.main import main
from w2s_drake.datasets.demo_dataset import DemoWriter
from w2s_drake.datasets.demo_run import (
    E2E_EPISODE_FN,
    DemoRunConfig,
    check_resumable,
    episode_specs,
    parse_scene_source,
)
from w2s_drake.evaluation.methods import get_method
from w2s_drake.learning import checkpoint as ckpt
from w2s_drake.learning.pointnet2 import SetAbstractionConfig
from w2s_drake.learning.policy_network import PolicyNetworkConfig
from w2s_drake.pipeline import PipelineConfig, run_pipeline_episode
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.scene_file import scene_from_yaml
from w2s_drake.skills.bc_policy import check_policy
from w2s_drake.skills.benchmarks import synthetic_approach_episode

# A network small enough for a training test to take seconds.
TINY = PolicyNetworkConfig(
    preset="custom",
    num_points=32,
    sa1=SetAbstractionConfig(16, 0.03, 8, [8, 8]),
    sa2=SetAbstractionConfig(8, 0.08, 8, [8, 16]),
    global_widths=[16, 32],
    hidden=16,
)


def _tiny(method: str, **overrides):
    config = e2e_preset("cpu", method, epochs=1, val_fraction=0.0, **overrides)
    return dc.replace(config, network=dc.replace(TINY, action=config.network.action))


def test_an_e2e_run_cycles_its_env_types_and_refuses_other_kinds(tmp_path):
    config = DemoRunConfig(episodes=8, env_types=[2, 5, 6], episode_fn=E2E_EPISODE_FN)
    specs = episode_specs(config)
    assert [parse_scene_source(s.source) for s in specs] == [2, 5, 6] * 2 + [2, 5]
    # The seeds are the run's as for every demo run: an e2e run with more
    # episodes extends one with fewer.
    shorter = episode_specs(dc.replace(config, episodes=3))
    assert [s.seed for s in shorter] == [s.seed for s in specs[:3]]
    with pytest.raises(ValueError, match="not the oracle's"):
        DemoRunConfig(env_types=[1])
    with pytest.raises(ValueError, match=r"env_types: \[7\]"):
        DemoRunConfig(env_types=[1, 7], episode_fn=E2E_EPISODE_FN)
    with pytest.raises(ValueError, match="no rollouts"):
        DemoRunConfig(env_types=[1], rollouts="r", episode_fn=E2E_EPISODE_FN)
    with pytest.raises(ValueError, match="not env<type>"):
        parse_scene_source("r|0|1")
    # A directory holding an e2e run is resumed only with the same env types.
    manifest = {"shards": [], "failed": [{"index": 0}], "config": dc.asdict(config)}
    check_resumable(config, manifest)
    with pytest.raises(ValueError, match=r"env_types \[2, 5, 6\] -> \[2\]"):
        check_resumable(dc.replace(config, env_types=[2]), manifest)


def test_the_cli_refuses_e2e_place_and_bad_env_types(tmp_path, capsys):
    out = tmp_path / "d"
    argv = ["demos", "--episodes", "2", "--out", str(out)]
    assert main([*argv, "--task", "e2e-place"]) == 2
    assert "wait for the place pipeline" in capsys.readouterr().err
    assert main([*argv, "--task", "e2e-grasp", "--env-types", "0-2"]) == 2
    assert "env_types: [0]" in capsys.readouterr().err
    assert not out.exists()


def _dataset(root, config, records):
    with DemoWriter(root, task="grasp", shard_size=5, config=config) as w:
        for r in records:
            w.add(r)
        w.flush(complete=True)
    return str(root)


def _demos(n=2, steps=5):
    rng = np.random.default_rng(0)
    return [
        synthetic_approach_episode(rng, steps=steps, points=64, index=i)
        for i in range(n)
    ]


def test_e2e_training_takes_only_e2e_demos_and_its_checkpoint_is_told_apart(
    tmp_path, capsys
):
    e2e = _dataset(tmp_path / "e2e", {"env_types": [1]}, _demos())
    oracle = _dataset(tmp_path / "oracle", {}, _demos(1))
    empty = _dataset(tmp_path / "empty", {"env_types": [1]}, [])
    with pytest.raises(ValueError, match="not end-to-end demonstrations"):
        train_e2e(_tiny("bc-ee", data=[oracle]), tmp_path / "x", progress=False)
    with pytest.raises(ValueError, match="holds no demonstration"):
        train_e2e(_tiny("bc-ee", data=[empty]), tmp_path / "x", progress=False)
    with pytest.raises(ValueError, match="no end-to-end demonstration dataset"):
        train_e2e(_tiny("bc-ee"), tmp_path / "x", progress=False)
    with pytest.raises(ValueError, match="an end-to-end policy is 'e2e'"):
        train_e2e(dc.replace(_tiny("bc-ee", data=[e2e]), role="bc2"), tmp_path / "x")
    with pytest.raises(ValueError, match="unknown end-to-end method"):
        e2e_preset("cpu", "bc2-ee")
    assert not (tmp_path / "x").exists()
    # The CLI says so in one line.
    code = main(
        ["train-baseline", "--method", "bc-joint", "--task", "grasp", "--data", empty]
        + ["--out", str(tmp_path / "o")]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2 and "holds no demonstration" in err and len(err.splitlines()) == 1

    metrics = train_e2e(_tiny("bc-joint", data=[e2e]), tmp_path / "j", progress=False)
    assert (
        metrics["train_episodes"] == 2 and "train_joint_mrad" in metrics["history"][0]
    )
    policy = check_policy(tmp_path / "j", task="grasp", role="e2e", action="joint")
    assert policy.role == "e2e"
    with pytest.raises(ckpt.CheckpointError, match="not bc2"):
        check_policy(tmp_path / "j", task="grasp", role="bc2")
    with pytest.raises(ckpt.CheckpointError, match="not skill"):
        check_policy(tmp_path / "j", task="grasp")
    with pytest.raises(ckpt.CheckpointError, match="not ee"):
        check_policy(tmp_path / "j", task="grasp", role="e2e", action="ee")
    # The pipeline refuses it for the other action space before simulating.
    config = PipelineConfig(chooser="bc-ee", bc_ee=str(tmp_path / "j"))
    with pytest.raises(ckpt.CheckpointError, match="not ee"):
        run_pipeline_episode(scene=_clutter(), config=config)


def test_the_registry_and_the_clis_know_both_e2e_methods():
    from w2s_drake.cli.evaluate import METHOD_NAMES
    from w2s_drake.cli.train_baseline import METHODS

    assert get_method("bc-ee").needs_e2e == "ee" and not get_method("bc-ee").needs_bc2
    assert get_method("bc-joint").needs_e2e == "joint"
    assert get_method("bc-joint").figures == ("fig2_end_to_end",)
    assert {"bc-ee", "bc-joint"} <= set(METHOD_NAMES) & set(METHODS)


def _clutter():
    return sp.SceneSpec(
        env_type=2,
        task="grasp",
        target=obj("target", sp.Box(size=[0.05, 0.05, 0.06]), [0.55, 0, 0.03]),
        obstacles=[
            obj("can", sp.Cylinder(radius=0.04, length=0.15), [0.5, 0.18, 0.075]),
            obj("block", sp.Box(size=[0.06, 0.06, 0.2]), [0.62, -0.15, 0.1]),
        ],
    )


class Still:
    """A joint-space policy that never moves nor closes the gripper."""

    task = "grasp"

    def initial_memory(self):
        return 0

    def act(self, obs, memory):
        return np.zeros(7), -1.0, memory + 1


def test_an_e2e_episode_runs_the_policy_from_the_initial_configuration_alone():
    config = PipelineConfig(chooser="bc-joint", e2e_max_steps=5, skill="/none")
    # No skill is loaded (its checkpoint does not exist): the policy is all.
    result = run_pipeline_episode(scene=_clutter(), config=config, e2e=Still())
    assert not result.success and not result.collision
    assert result.stage == "skill" and result.failure_reason == "timeout"
    assert result.steps == 5 and result.reach_steps == 0 and result.q_start is None
    assert result.sim_s > 0 and {"build", "skill"} <= set(result.wall_s)


@pytest.mark.slow
def test_e2e_demos_to_a_trained_policy_to_an_evaluated_episode(tmp_path):
    """The whole chain at toy size: an end-to-end demonstration run of 2 episodes
    in generated env type 1 scenes (resumed: nothing run twice), a BC-EE policy
    trained on it for one epoch, and a bc-ee episode of the pipeline with it."""
    from w2s_drake.datasets.demo_dataset import DemoDataset
    from w2s_drake.datasets.demo_run import run_demos

    config = DemoRunConfig(
        episodes=2, env_types=[1], episode_fn=E2E_EPISODE_FN, out=str(tmp_path / "d")
    )
    summary = run_demos(config)
    assert summary["succeeded"] >= 1, summary
    assert run_demos(config)["ran"] == 0
    for demo in DemoDataset(tmp_path / "d"):
        assert parse_scene_source(demo.spec.source) == 1
        scene = scene_from_yaml(demo.scene_yaml)
        assert scene.env_type == 1 and scene.obstacles
        # From the initial configuration to the grasp: one close, at the end.
        np.testing.assert_allclose(demo.q[0], panda.Q_HOME, atol=1e-3)
        assert demo.gripper[-1] == 1 and demo.gripper.sum() == 1
        assert demo.target_raw_count.max() > 0
    train = _tiny("bc-ee", data=[config.out])
    train_e2e(train, tmp_path / "bc", progress=False)
    policy = check_policy(tmp_path / "bc", task="grasp", role="e2e", action="ee")
    result = run_pipeline_episode(
        scene=_clutter(),
        config=PipelineConfig(chooser="bc-ee", e2e_max_steps=10),
        e2e=policy,
    )
    # An untrained policy: whatever it does is an outcome of the one stage.
    assert result.stage in ("", "skill") and result.success == (result.stage == "")
    assert 1 <= result.steps <= 10 and result.sim_s > 0
