"""Fault injection for w2s train-skill: a checkpoint it did not start is never
overwritten, a missing device and a truncated training state are one-line errors
raised before data preparation, with nothing written."""

import dataclasses as dc
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import load_file
from w2s_test_networks import TINY_POLICY

from w2s_drake.cli.main import main
from w2s_drake.datasets.demo_dataset import DemoWriter
from w2s_drake.learning import checkpoint as ckpt
from w2s_drake.learning.bc_dataset import ActionNormalisation
from w2s_drake.learning.bc_training import (
    TrainConfig,
    train_skill,
    write_initial_checkpoint,
)
from w2s_drake.skills.benchmarks import synthetic_approach_episode

torch.set_num_threads(1)

TINY = TINY_POLICY


def _records(n=4):
    rng = np.random.default_rng(0)
    return [
        synthetic_approach_episode(rng, steps=4, points=64, index=i) for i in range(n)
    ]


def _config(**kw) -> TrainConfig:
    base = TrainConfig(network=TINY, epochs=1, batch_episodes=2, chunk_len=3)
    return dc.replace(base, **kw)


def _files(root: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(root.iterdir()) if p.is_file()}


@pytest.fixture
def shipped(tmp_path) -> Path:
    """A copy of a shipped skill: weights, config, normalisation, gripper.json and
    no training state."""
    path = tmp_path / "grasp_copy"
    write_initial_checkpoint(_config(), path, ActionNormalisation())
    ckpt.save_gripper_logit_offset(path, 1.0)
    return path


def _cli(capsys, *argv) -> tuple[int, list[str]]:
    code = main(["train-skill", "--task", "grasp", "--no-progress", *argv])
    return code, capsys.readouterr().err.strip().splitlines()


@pytest.mark.parametrize("resume", [False, True], ids=["fresh", "resume"])
def test_a_checkpoint_it_did_not_start_is_never_overwritten(
    tmp_path, shipped, capsys, resume
):
    before = _files(shipped)
    # --data does not exist: the refusal must come before data preparation.
    args = ["--out", str(shipped), "--data", str(tmp_path / "no_demos")]
    code, err = _cli(capsys, *args, *(["--resume"] if resume else []))
    assert code == 2 and len(err) == 1
    assert "did not start" in err[0] and "gripper.json" in err[0]
    assert _files(shipped) == before


def test_resuming_a_truncated_training_state_is_one_line(tmp_path, capsys):
    out = tmp_path / "ckpt"
    train_skill(_config(), out, records=_records(), progress=False)
    state = out / ckpt.TRAINING_STATE
    state.write_bytes(state.read_bytes()[: state.stat().st_size // 2])
    before = _files(out)
    with pytest.raises(ckpt.CheckpointError, match="training_state.safetensors: not"):
        train_skill(_config(epochs=2), out, resume=True, records=_records())
    assert _files(out) == before


def test_a_finished_run_is_not_trained_over_without_resume(tmp_path):
    out = tmp_path / "ckpt"
    train_skill(_config(), out, records=_records(), progress=False)
    before = _files(out)
    with pytest.raises(ValueError, match="pass --resume"):
        train_skill(_config(), out, records=_records(), progress=False)
    assert _files(out) == before


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA")
def test_cuda_without_cuda_is_refused_before_data_preparation(tmp_path, capsys):
    args = ["--out", str(tmp_path / "c"), "--data", str(tmp_path / "no_demos")]
    code, err = _cli(capsys, *args, "--device", "cuda")
    assert code == 2 and len(err) == 1 and "CUDA is not available" in err[0]
    assert not (tmp_path / "c").exists()


def test_out_pointing_at_a_file_is_one_line(tmp_path, capsys):
    with DemoWriter(tmp_path / "demos", task="grasp", shard_size=3, config={}) as w:
        for record in _records():
            w.add(record)
        w.flush(complete=True)
    (tmp_path / "notes").write_text("mine")
    args = ["--out", str(tmp_path / "notes"), "--data", str(tmp_path / "demos")]
    code, err = _cli(capsys, *args)
    assert code == 2 and len(err) == 1 and "is a file" in err[0]
    assert (tmp_path / "notes").read_text() == "mine"


@pytest.mark.slow
def test_training_resumes_after_kill_9_to_the_uninterrupted_weights(tmp_path):
    """SIGKILL a training run after some epochs; --resume ends on the weights of a
    run that never stopped (bit for bit, on the CPU)."""
    config = _config(epochs=8)
    reference = tmp_path / "reference"
    train_skill(config, reference, records=_records(), progress=False)
    out = tmp_path / "killed"
    script = (
        "import dataclasses as dc, sys\n"
        "import torch\n"
        "torch.set_num_threads(1)\n"
        "import test_training_faults as t\n"
        f"t.train_skill(t._config(epochs=8), {str(out)!r}, records=t._records(), "
        "progress=False)\n"
    )
    here = str(Path(__file__).parent)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([here, *sys.path])}
    proc = subprocess.Popen([sys.executable, "-c", script], env=env)
    metrics = out / ckpt.METRICS
    while proc.poll() is None and not (
        metrics.exists() and json.loads(metrics.read_text())["epochs"] >= 2
    ):
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run finished before the kill"
    train_skill(config, out, resume=True, records=_records(), progress=False)
    for name in (ckpt.WEIGHTS, ckpt.BEST_WEIGHTS):
        a = load_file(str(reference / name))
        b = load_file(str(out / name))
        assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
