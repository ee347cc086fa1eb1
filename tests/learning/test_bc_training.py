import dataclasses as dc
import json

import numpy as np
import pytest
import torch
from pydrake.math import RigidTransform
from safetensors.torch import load_file
from w2s_test_networks import TINY_POLICY

from w2s_drake.cli.main import main
from w2s_drake.datasets.demo_dataset import DemoWriter
from w2s_drake.learning import checkpoint as ckpt
from w2s_drake.learning.bc_dataset import (
    ActionNormalisation,
    Batch,
    build_samples,
    split_by_object,
    step_cloud,
)
from w2s_drake.learning.bc_training import (
    TrainConfig,
    constant_baseline,
    train_preset,
    train_skill,
)
from w2s_drake.learning.pointnet2 import SamplingIndices
from w2s_drake.skills.bc_policy import BCSkillPolicy
from w2s_drake.skills.benchmarks import synthetic_approach_episode
from w2s_drake.skills.skill_execution import Observation

torch.set_num_threads(1)

TINY = TINY_POLICY


def _records(n=6, steps=7, seed=0):
    rng = np.random.default_rng(seed)
    return [
        synthetic_approach_episode(rng, steps=steps, points=64, index=i)
        for i in range(n)
    ]


def _config(**kw) -> TrainConfig:
    base = TrainConfig(
        network=TINY, epochs=2, batch_episodes=2, chunk_len=3, lr=1e-3, seed=3
    )
    return dc.replace(base, **kw)


def _weights(path):
    return load_file(str(path / ckpt.WEIGHTS))


def test_two_epoch_smoke_run_writes_the_checkpoint(tmp_path):
    metrics = train_skill(_config(), tmp_path, records=_records(), progress=False)
    for name in (
        ckpt.CONFIG,
        ckpt.NORMALISATION,
        ckpt.WEIGHTS,
        ckpt.BEST_WEIGHTS,
        ckpt.TRAINING_STATE,
        ckpt.METRICS,
        ckpt.CURVES,
    ):
        assert (tmp_path / name).is_file(), name
    assert metrics["epochs"] == 2 and len(metrics["history"]) == 2
    # Three objects (box/0..2): one held out whole for validation.
    assert metrics["val_episodes"] == 2 and metrics["train_episodes"] == 4
    last = metrics["history"][-1]
    for key in ("train_loss", "train_pose_mm", "val_loss", "val_pose_mm", "val_bce"):
        assert np.isfinite(last[key]), key
    assert metrics["train_steps"] == 4 * 7
    assert metrics["val_constant_baseline"]["val_pose_mm"] > 0
    assert (tmp_path / ckpt.CURVES).read_bytes()[:4] == b"\x89PNG"
    stored = ckpt.load_config(tmp_path, TrainConfig)
    assert stored == _config()


@pytest.mark.slow
def test_training_reduces_the_loss(tmp_path):
    config = _config(epochs=10, val_fraction=0.0, lr=3e-3)
    metrics = train_skill(config, tmp_path, records=_records(n=4), progress=False)
    losses = [h["train_loss"] for h in metrics["history"]]
    assert losses[-1] < 0.9 * losses[0]


def test_determinism_under_a_seed(tmp_path):
    records = _records()
    train_skill(_config(), tmp_path / "a", records=records, progress=False)
    train_skill(_config(), tmp_path / "b", records=records, progress=False)
    train_skill(_config(seed=4), tmp_path / "c", records=records, progress=False)
    a, b, c = (_weights(tmp_path / x) for x in "abc")
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)


def test_resume_equals_an_uninterrupted_run(tmp_path):
    records = _records()
    train_skill(_config(epochs=3), tmp_path / "whole", records=records, progress=False)
    train_skill(_config(epochs=1), tmp_path / "split", records=records, progress=False)
    with pytest.raises(ValueError, match="pass --resume"):
        train_skill(_config(epochs=3), tmp_path / "split", records=records)
    with pytest.raises(ValueError, match="differs"):
        train_skill(
            _config(epochs=3, lr=1e-2),
            tmp_path / "split",
            records=records,
            resume=True,
        )
    metrics = train_skill(
        _config(epochs=3),
        tmp_path / "split",
        records=records,
        resume=True,
        progress=False,
    )
    assert [h["epoch"] for h in metrics["history"]] == [1, 2, 3]
    whole, split = _weights(tmp_path / "whole"), _weights(tmp_path / "split")
    assert all(torch.equal(whole[k], split[k]) for k in whole)


def test_checkpoint_round_trip_through_the_policy(tmp_path):
    records = _records()
    train_skill(_config(), tmp_path, records=records, progress=False)
    policy = BCSkillPolicy(tmp_path, weights="last")
    assert policy.task == "grasp"
    # The policy's action equals the network's on the same cached inputs.
    record = records[0]
    samples = build_samples([record], TINY)
    batch = Batch.collate(samples)
    with torch.no_grad():
        out, _ = policy.network(batch.points, batch.empty, batch.sampling)
    norm = policy.normalisation
    memory = policy.initial_memory()
    for t in range(record.num_steps):
        obs = Observation(
            record.target_cloud_E[t],
            int(record.target_raw_count[t]),
            RigidTransform(record.X_WE[t]),
            t,
        )
        a, logit, memory = policy.act(obs, memory)
        want_t = norm.denormalise(out["translation"][0, t].double()).numpy()
        assert np.allclose(a.translation(), want_t, atol=1e-5)
        assert logit == pytest.approx(float(out["gripper_logit"][0, t]), abs=1e-5)
    assert memory[0].shape == (1, 16) and memory[0].dtype == np.float32
    # The policy holds no episode state: the same memory gives the same answer.
    obs = Observation(record.target_cloud_E[3], 64, RigidTransform(), 3)
    a1, l1, m1 = policy.act(obs, memory)
    a2, l2, m2 = policy.act(obs, memory)
    assert a1.IsExactlyEqualTo(a2) and l1 == l2 and np.array_equal(m1[0], m2[0])


def test_policy_empty_cloud_steps_the_lstm(tmp_path):
    train_skill(_config(epochs=1), tmp_path, records=_records(), progress=False)
    policy = BCSkillPolicy(tmp_path)
    memory = policy.initial_memory()
    empty = Observation(np.zeros((0, 3), np.float32), 0, RigidTransform(), 0)
    a, logit, next_memory = policy.act(empty, memory)
    assert np.isfinite(logit) and np.isfinite(a.translation()).all()
    assert not np.array_equal(next_memory[1], memory[1])
    # Zero points but a raw count (should not happen) is treated as empty too.
    a2, logit2, _ = policy.act(
        Observation(np.zeros((0, 3), np.float32), 5, RigidTransform(), 0), memory
    )
    assert logit2 == logit


def test_step_cloud_and_split_by_object():
    points, empty = step_cloud(np.zeros((0, 3)), 0, 8)
    assert empty and points.shape == (8, 3) and not points.any()
    cloud = np.arange(30, dtype=np.float32).reshape(10, 3)
    points, empty = step_cloud(cloud, 10, 4)
    assert not empty and points.shape == (4, 3)
    samples = build_samples(_records(n=6), TINY)
    train, val = split_by_object(samples, 0.3, np.random.default_rng(0))
    held = {samples[i].object_key for i in val}
    assert len(held) == 1 and sorted(train + val) == list(range(6))
    assert not held & {samples[i].object_key for i in train}


def test_batch_chunks_cover_the_padded_episodes():
    samples = build_samples(
        [*_records(n=1, steps=5), *_records(n=1, steps=3, seed=1)], TINY
    )
    batch = Batch.collate(samples)
    assert batch.points.shape == (2, 5, 32, 3)
    assert batch.mask.sum(1).tolist() == [5, 3]
    assert torch.equal(batch.actions[1, 4], torch.eye(4))
    chunks = list(batch.chunks(2))
    assert [c.points.shape[1] for c in chunks] == [2, 2, 1]
    glued = torch.cat([c.sampling.groups1 for c in chunks], dim=1)
    assert torch.equal(glued, batch.sampling.groups1)
    assert isinstance(batch.sampling, SamplingIndices)


def test_normalisation_from_records():
    norm = ActionNormalisation.from_records(_records())
    t = torch.tensor([[0.0, 0.0, 0.0]])
    assert norm.translation_mean[2] > 0  # the synthetic gripper moves along +z
    assert torch.allclose(
        norm.denormalise(t)[0, 2], torch.tensor(norm.translation_mean[2])
    )
    with pytest.raises(ValueError, match="std"):
        ActionNormalisation(translation_std=[1.0, 0.0, 1.0])


def test_the_constant_baseline_is_the_error_of_an_input_blind_policy():
    records = _records()
    samples = build_samples(records, TINY, progress=False)
    norm = ActionNormalisation.from_records(samples)
    baseline = constant_baseline(samples, norm)
    t = np.concatenate([r.actions[:, :3, 3] for r in records])
    expected = np.linalg.norm(t - np.mean(t, axis=0), axis=1).mean()
    assert baseline["val_translation_mm"] == pytest.approx(1e3 * expected, rel=1e-4)
    # Every step of one episode the same, pure translation: nothing to beat.
    still = dc.replace(samples[0], actions=np.tile(samples[0].actions[:1], (7, 1, 1)))
    still.actions[:, :3, :3] = np.eye(3)
    zero = constant_baseline([still], ActionNormalisation.from_records([still]))
    assert zero == pytest.approx(
        {"val_pose_mm": 0, "val_translation_mm": 0, "val_rotation_deg": 0}, abs=1e-3
    )


def test_train_config_validation_and_presets():
    with pytest.raises(ValueError, match="chunk_len"):
        TrainConfig(chunk_len=0)
    with pytest.raises(ValueError, match="task"):
        TrainConfig(task="push")
    assert train_preset("cpu").network.preset == "cpu"
    assert train_preset("paper", epochs=3).epochs == 3
    assert train_preset("cpu").lr == 1e-4


def test_cli_trains_from_a_demo_dataset(tmp_path, capsys):
    with DemoWriter(tmp_path / "demos", task="grasp", shard_size=3, config={}) as w:
        for record in _records(n=4, steps=4):
            w.add(record)
        w.flush(complete=True)
    out = tmp_path / "ckpt"
    common = ["--data", str(tmp_path / "demos"), "--batch-episodes", "4"]
    common += ["--no-progress"]
    grasp = ["train-skill", "--task", "grasp", "--out", str(out), *common]
    assert main([*grasp, "--epochs", "1", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["epochs"] == 1 and summary["preset"] == "cpu"
    assert main([*grasp, "--epochs", "2", "--resume"]) == 0
    assert json.loads((out / ckpt.METRICS).read_text())["epochs"] == 2
    # A place run on grasp demos is refused with a message.
    place = ["train-skill", "--task", "place", "--out", str(tmp_path / "p"), *common]
    assert main(place) == 2
    assert "holds 'grasp' demos, training 'place'" in capsys.readouterr().err


def test_gripper_logit_offset_lowers_the_logit_only(tmp_path):
    records = _records()
    train_skill(_config(epochs=1), tmp_path, records=records, progress=False)
    record = records[0]
    obs = Observation(
        record.target_cloud_E[2], int(record.target_raw_count[2]), RigidTransform(), 2
    )
    plain = BCSkillPolicy(tmp_path)
    assert plain.gripper_logit_offset == 0.0
    a0, logit0, m0 = plain.act(obs, plain.initial_memory())
    # From the checkpoint's gripper.json ...
    ckpt.save_gripper_logit_offset(tmp_path, 1.5)
    saved = BCSkillPolicy(tmp_path)
    a1, logit1, m1 = saved.act(obs, saved.initial_memory())
    assert logit1 == pytest.approx(logit0 - 1.5, abs=1e-6)
    assert a1.IsExactlyEqualTo(a0) and np.array_equal(m1[1], m0[1])
    # ... or given, which wins over the file.
    given = BCSkillPolicy(tmp_path, gripper_logit_offset=-0.5)
    assert given.act(obs, given.initial_memory())[1] == pytest.approx(logit0 + 0.5)
    with pytest.raises(ValueError, match="finite"):
        BCSkillPolicy(tmp_path, gripper_logit_offset=float("nan"))
    (tmp_path / ckpt.GRIPPER).write_text('{"offset": 1}')
    with pytest.raises(ValueError, match="logit_offset"):
        BCSkillPolicy(tmp_path)
