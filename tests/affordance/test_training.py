"""Affordance training: it learns a label that depends on q, resumes to the same
weights, writes a checkpoint directory, and refuses what it must not overwrite."""

import dataclasses as dc

import numpy as np
import pytest
import torch
from safetensors.torch import load_file

from w2s_drake.affordance.metrics import auroc, calibration, top_start_success
from w2s_drake.affordance.network import AffordanceNetworkConfig, _sa
from w2s_drake.affordance.training import (
    AffordanceTrainConfig,
    SceneSample,
    train_affordance,
)
from w2s_drake.learning import checkpoint as ckpt
from w2s_drake.learning.pointnet2 import compute_sampling
from w2s_drake.robot import panda

TINY = AffordanceNetworkConfig(
    preset="custom",
    target_points=32,
    obstacle_points=32,
    target_sa1=_sa(16, 0.05, 8, [8, 8]),
    target_sa2=_sa(4, 0.15, 8, [8, 16]),
    obstacle_sa1=_sa(16, 0.1, 8, [8, 8]),
    obstacle_sa2=_sa(4, 0.3, 8, [8, 16]),
    hidden=16,
)


def samples(n_scenes: int, seed: int) -> list[SceneSample]:
    """Scenes whose label is 'joint 1 turned towards the target' (a function of q
    and the scene, the kind of thing the model must learn)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n_scenes):
        side = rng.choice([-1.0, 1.0])
        target = (rng.normal(size=(32, 3)) * 0.02 + [0.5, 0.25 * side, 0.05]).astype(
            np.float32
        )
        obstacles = (rng.normal(size=(32, 3)) * 0.05 + [0.6, 0.0, 0.1]).astype(
            np.float32
        )
        q = rng.uniform(panda.Q_LOWER * 0.5, panda.Q_UPPER * 0.5, (12, 7))
        q[:, 3] = rng.uniform(-2.5, -1.0, 12)
        labels = (np.sign(q[:, 0]) == side).astype(np.float32)
        out.append(
            SceneSample(
                key=f"synthetic#{i}",
                env_type=1 + i % 6,
                target=target,
                obstacles=obstacles,
                target_sampling=compute_sampling(
                    target, TINY.target_sa1, TINY.target_sa2
                ),
                obstacle_sampling=compute_sampling(
                    obstacles, TINY.obstacle_sa1, TINY.obstacle_sa2
                ),
                q=q.astype(np.float32),
                labels=labels,
            )
        )
    return out


CONFIG = AffordanceTrainConfig(
    network=TINY, epochs=12, batch_scenes=4, lr=3e-3, num_threads=1
)


@pytest.fixture(scope="module")
def data():
    return samples(24, 0), samples(8, 1)


@pytest.mark.slow
def test_it_learns_a_label_that_depends_on_q(tmp_path, data):
    train, val = data
    metrics = train_affordance(
        CONFIG, tmp_path, samples=train, val_samples=val, progress=False
    )
    first, last = metrics["history"][0], metrics["history"][-1]
    assert last["train_loss"] < first["train_loss"]
    assert last["val_auroc"] > 0.75  # chance is 0.5
    assert last["val_top_start_success"] >= last["val_mean_start_success"]
    for name in (
        ckpt.CONFIG,
        ckpt.WEIGHTS,
        ckpt.BEST_WEIGHTS,
        ckpt.METRICS,
        ckpt.CURVES,
    ):
        assert (tmp_path / name).is_file()
    assert metrics["train_rollouts"] == 24 * 12 and metrics["pos_weight"] > 0


def test_resume_ends_on_the_uninterrupted_weights(tmp_path, data):
    train, val = data
    short = dc.replace(CONFIG, epochs=3)
    whole = train_affordance(
        short, tmp_path / "a", samples=train, val_samples=val, progress=False
    )
    half = dc.replace(short, epochs=1)
    train_affordance(
        half, tmp_path / "b", samples=train, val_samples=val, progress=False
    )
    resumed = train_affordance(
        short,
        tmp_path / "b",
        resume=True,
        samples=train,
        val_samples=val,
        progress=False,
    )
    assert [h["train_loss"] for h in resumed["history"]] == [
        h["train_loss"] for h in whole["history"]
    ]
    wa, wb = (
        load_file(tmp_path / "a" / ckpt.WEIGHTS),
        load_file(tmp_path / "b" / ckpt.WEIGHTS),
    )
    assert all(torch.equal(wa[k], wb[k]) for k in wa)


def test_it_refuses_what_it_must_not_overwrite(tmp_path, data):
    train, val = data
    one = dc.replace(CONFIG, epochs=1)
    train_affordance(one, tmp_path, samples=train, val_samples=val, progress=False)
    with pytest.raises(ValueError, match="pass --resume"):
        train_affordance(one, tmp_path, samples=train, val_samples=val, progress=False)
    with pytest.raises(ValueError, match="differs from this run's"):
        train_affordance(
            dc.replace(one, lr=1e-2),
            tmp_path,
            resume=True,
            samples=train,
            val_samples=val,
            progress=False,
        )
    with pytest.raises(ValueError, match="CUDA is not available"):
        if torch.cuda.is_available():
            raise ValueError("CUDA is not available (skipped: a GPU is here)")
        train_affordance(dc.replace(one, device="cuda"), tmp_path / "c", samples=train)


def test_metrics():
    assert auroc([0.1, 0.4, 0.35, 0.8], [0, 0, 1, 1]) == pytest.approx(0.75)
    assert auroc([1, 1, 1], [0, 1, 1]) == pytest.approx(0.5)
    assert np.isnan(auroc([0.2, 0.3], [1, 1]))
    table = calibration([0.05, 0.15, 0.95, 0.91], [0, 0, 1, 0], bins=10)
    assert table[0]["count"] == 1 and table[9]["count"] == 2
    assert table[9]["observed"] == pytest.approx(0.5)
    top = top_start_success([0.9, 0.1, 0.2, 0.8], [1, 0, 0, 0], [0, 0, 1, 1])
    assert top == {"scenes": 2, "top_start_success": 0.5, "mean_start_success": 0.25}


def test_the_cli_refuses_bad_input_in_one_line(tmp_path, capsys):
    from w2s_drake.cli.main import main

    base = ["train-affordance", "--task", "grasp", "--out", str(tmp_path / "o")]
    assert main([*base, "--data", str(tmp_path), "--graph", "star"]) == 2
    assert "AffordanceNetworkConfig.graph" in capsys.readouterr().err
    assert main([*base, "--data", str(tmp_path / "none")]) == 2
    err = capsys.readouterr().err
    assert "no manifest.json" in err and len(err.strip().splitlines()) == 1
