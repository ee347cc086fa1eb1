"""scripts/tools/ship_skill.py: MODEL.md written from a run's own files, with the
demos' approach bands in the recorded command and a table per evaluation."""

import importlib.util
import json
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "tools" / "ship_skill.py"
spec = importlib.util.spec_from_file_location("ship_skill", SCRIPT)
ship_skill = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ship_skill)


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def _checkpoint(root: Path) -> Path:
    _write(
        root / "config.yaml",
        "task: grasp\ndata: [demos]\nval_data: [val]\nepochs: 12\nseed: 0\n"
        "lr: 0.0001\nbatch_episodes: 8\nchunk_len: 8\nnum_threads: 2\n"
        "network:\n  preset: cpu\n  num_points: 256\n",
    )
    metrics = {
        "history": [
            {"train_samples_per_s": 79.0, "val_pose_mm": 1.44, "train_pose_mm": 1.42}
        ],
        "best": {"epoch": 8},
        "train_s": 600.0,
        "prepare_s": 30.0,
        "epochs": 12,
        "parameters": 433578,
        "train_episodes": 930,
        "train_steps": 39478,
        "val_episodes": 190,
    }
    _write(root / "metrics.json", json.dumps(metrics))
    return root


def _demos(root: Path) -> Path:
    counts = {"succeeded": 930, "attempted": 1000, "success_rate": 0.93}
    _write(root / "manifest.json", json.dumps({"counts": counts}))
    _write(
        root / "run_config.yaml",
        "task: grasp\nepisodes: 1000\nsplit: train\nseed: 3\nout: demos\n"
        "executor:\n  backend: ray\n  workers: 2\n"
        "episode_fn: pkg.mod:unvalidated\n"
        "approach_bands:\n  horizontal: 1.0\n  oblique: 1.0\n  top: 1.0\n",
    )
    return root


def _evaluation(root: Path, band: str, per_band: dict) -> Path:
    _write(
        root / "config.yaml",
        "task: grasp\ncheckpoint: ckpt\nweights: best\nepisodes: 200\nseed: 0\n"
        f"split: test\ngripper_logit_offset: 1.0\noracle: true\nout: {root.name}\n"
        f"approach_band: '{band}'\nexecutor:\n  backend: ray\n  workers: 2\n",
    )
    learnt = {
        "succeeded": 177,
        "episodes": 200,
        "success_rate": 0.885,
        "failure_reasons": {"collision": 7, "object not held after the lift": 16},
        "per_band": per_band,
    }
    _write(root / "summary.json", json.dumps({"split": "test", "learnt": learnt}))
    return root


def test_the_record_names_the_bands_and_tables_every_evaluation(tmp_path):
    ckpt = _checkpoint(tmp_path / "ckpt")
    data = _demos(tmp_path / "demos")
    open_ = _evaluation(tmp_path / "eval_open", "", {})
    bands = _evaluation(
        tmp_path / "eval_all",
        "all",
        {"horizontal": [55, 66], "oblique": [60, 67], "top": [62, 67]},
    )
    out = tmp_path / "models" / "grasp_cpu"
    out.mkdir(parents=True)
    text = ship_skill.write_record(ckpt, data, [open_, bands], out)
    demos = next(line for line in text.splitlines() if line.startswith("w2s demos"))
    assert "--episode-fn pkg.mod:unvalidated" in demos
    assert "--approach-bands horizontal=1,oblique=1,top=1" in demos
    evals = [line for line in text.splitlines() if line.startswith("w2s eval-skill")]
    assert len(evals) == 2 and "--approach-band" not in evals[0]
    assert "--approach-band all" in evals[1]
    assert "--gripper-logit-offset 1" in evals[1]
    assert "approach band **all**" in text and "`eval_summary_all.json`" in text
    rows = [line for line in text.splitlines() if line.startswith("| learnt |")]
    assert len(rows) == 2
    assert "| 177 / 200 | 88.5 % | - |" in rows[0]
    assert "horizontal 55 / 66, oblique 60 / 67, top 62 / 67" in rows[1]


def test_a_record_without_an_evaluation_says_it_is_not_measured(tmp_path):
    out = tmp_path / "models" / "grasp_cpu"
    out.mkdir(parents=True)
    text = ship_skill.write_record(
        _checkpoint(tmp_path / "ckpt"), _demos(tmp_path / "demos"), [], out
    )
    assert "Not measured yet" in text and "w2s eval-skill" not in text.split("```")[1]
