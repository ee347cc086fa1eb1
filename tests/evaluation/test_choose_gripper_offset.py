"""scripts/tools/choose_gripper_offset.py: the offset is chosen by its rule from a
validation sweep of the checkpoint's current weights, and refused otherwise."""

import hashlib
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest
from pydrake.common.yaml import yaml_dump_typed

from w2s_drake.evaluation.skill_evaluation import SkillEvalConfig
from w2s_drake.learning.checkpoint import gripper_logit_offset

SCRIPT = (
    Path(__file__).resolve().parents[2]
    / "scripts"
    / "tools"
    / "choose_gripper_offset.py"
)
spec = importlib.util.spec_from_file_location("choose_gripper_offset", SCRIPT)
tool = importlib.util.module_from_spec(spec)
spec.loader.exec_module(tool)


def checkpoint(tmp_path) -> Path:
    ckpt = tmp_path / "skill"
    ckpt.mkdir()
    (ckpt / "best_weights.safetensors").write_bytes(b"weights v1")
    return ckpt


def sweep_run(
    tmp_path, ckpt, offset, succeeded, *, split="val", episodes=50, weights=None
):
    d = tmp_path / f"eval_off{offset}_{split}_{episodes}"
    d.mkdir()
    config = SkillEvalConfig(
        task="grasp",
        checkpoint=str(ckpt),
        episodes=episodes,
        seed=1,
        split=split,
        gripper_logit_offset=offset,
        oracle=False,
        out=str(d),
        approach_band="all",
    )
    (d / "config.yaml").write_text(yaml_dump_typed(config))
    data = weights or (ckpt / "best_weights.safetensors").read_bytes()
    (d / "weights.sha256").write_text(hashlib.sha256(data).hexdigest() + "\n")
    summary = {"learnt": {"episodes": episodes, "succeeded": succeeded}}
    (d / "summary.json").write_text(json.dumps(summary))
    return d


def test_chooses_the_most_successes_and_writes_gripper_json(tmp_path):
    ckpt = checkpoint(tmp_path)
    runs = [
        sweep_run(tmp_path, ckpt, x, n)
        for x, n in [(0.0, 40), (0.5, 44), (1.0, 47), (1.5, 45), (2.0, 30)]
    ]
    out = subprocess.run(
        [
            sys.executable,
            str(SCRIPT),
            "--checkpoint",
            str(ckpt),
            *map(str, runs),
            "--json",
        ],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["chosen"] == 1.0
    assert gripper_logit_offset(ckpt) == 1.0


def test_a_tie_goes_to_the_peak_then_the_smaller_offset():
    rows = [
        {"offset": 0.0, "succeeded": 46},
        {"offset": 0.5, "succeeded": 30},
        {"offset": 1.0, "succeeded": 46},
        {"offset": 1.5, "succeeded": 45},
    ]
    # 0.0 and 1.0 tie; 1.0's neighbours did better (a peak, not an edge).
    assert tool.choose(rows)["offset"] == 1.0
    flat = [{"offset": x, "succeeded": 40} for x in (0.0, 0.5, 1.0)]
    # All equal: the middle one has two neighbours, the ends one each.
    assert tool.choose(flat)["offset"] == 0.5
    two = [{"offset": x, "succeeded": 40} for x in (0.0, 0.5)]
    assert tool.choose(two)["offset"] == 0.0


def test_refuses_the_test_split_other_weights_and_mixed_episodes(tmp_path):
    ckpt = checkpoint(tmp_path)
    good = sweep_run(tmp_path, ckpt, 0.0, 40)
    with pytest.raises(ValueError, match="choose on 'val' only"):
        tool.read_sweep(ckpt, [good, sweep_run(tmp_path, ckpt, 1.0, 45, split="test")])
    stale = sweep_run(tmp_path, ckpt, 0.5, 45, weights=b"weights v0")
    with pytest.raises(ValueError, match="other weights"):
        tool.read_sweep(ckpt, [good, stale])
    with pytest.raises(ValueError, match="differ from the others"):
        tool.read_sweep(ckpt, [good, sweep_run(tmp_path, ckpt, 2.0, 20, episodes=20)])
    # The command says so in one line and writes nothing.
    out = subprocess.run(
        [sys.executable, str(SCRIPT), "--checkpoint", str(ckpt), str(good), str(stale)],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2
    assert "other weights" in out.stderr and "Traceback" not in out.stderr
    assert not (ckpt / "gripper.json").exists()
