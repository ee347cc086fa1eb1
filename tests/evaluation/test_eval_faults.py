"""Fault injection for w2s eval-skill: a broken checkpoint exits 2 with one line and
records nothing; episode errors are errors, not failures, and a rerun runs them."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from w2s_test_eval import flaky_eval, synthetic_eval, tiny_checkpoint

from w2s_drake.cli.main import main
from w2s_drake.evaluation import skill_evaluation as ev
from w2s_drake.learning import checkpoint as ckpt


@pytest.fixture
def checkpoint(tmp_path):
    return Path(tiny_checkpoint(tmp_path / "skill"))


def _eval_cli(tmp_path, checkpoint, capsys, *extra):
    out = tmp_path / "eval"
    argv = ["eval-skill", "--task", "grasp", "--checkpoint", str(checkpoint)]
    argv += ["--out", str(out), "--episodes", "2", "--no-progress", *extra]
    code = main(argv)
    return code, capsys.readouterr().err.strip(), out


def _truncate(path: Path):
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _shrink_hidden(checkpoint: Path):
    config = yaml.safe_load((checkpoint / ckpt.CONFIG).read_text())
    config["network"]["hidden"] = 8  # the weights are of hidden 16
    (checkpoint / ckpt.CONFIG).write_text(yaml.safe_dump(config))


@pytest.mark.parametrize(
    "break_it, message",
    [
        (lambda c: _truncate(c / ckpt.BEST_WEIGHTS), "best_weights.safetensors: not"),
        (lambda c: (c / ckpt.NORMALISATION).unlink(), "normalisation.json: missing"),
        (lambda c: (c / ckpt.NORMALISATION).write_text("{"), "normalisation.json"),
        (_shrink_hidden, "do not fit config.yaml's network"),
        (lambda c: (c / ckpt.CONFIG).write_text("task: [grasp"), "config.yaml: not"),
        (lambda c: (c / ckpt.GRIPPER).write_text("{}"), "gripper.json"),
    ],
    ids=["truncated", "no-normalisation", "bad-normalisation", "sizes", "yaml", "gr"],
)
def test_a_broken_checkpoint_exits_2_in_one_line_and_records_nothing(
    tmp_path, checkpoint, capsys, break_it, message
):
    break_it(checkpoint)
    code, err, out = _eval_cli(tmp_path, checkpoint, capsys)
    assert code == 2
    assert len(err.splitlines()) == 1 and message in err, err
    assert not out.exists()


def test_a_grasp_checkpoint_is_refused_for_place(tmp_path, checkpoint, capsys):
    code, err, out = _eval_cli(tmp_path, checkpoint, capsys, "--task", "place")
    assert code == 2
    assert len(err.splitlines()) == 1 and "is a grasp skill" in err
    assert not out.exists()


def test_a_broken_checkpoint_leaves_earlier_results_untouched(
    tmp_path, checkpoint, capsys
):
    cfg = ev.SkillEvalConfig(
        checkpoint=str(checkpoint),
        episodes=4,
        out=str(tmp_path / "eval"),
        episode_fn="w2s_test_eval:synthetic_eval",
    )
    ev.evaluate_skill(cfg)
    before = {p.name: p.read_bytes() for p in (tmp_path / "eval").iterdir()}
    _truncate(checkpoint / ckpt.BEST_WEIGHTS)
    with pytest.raises(ckpt.CheckpointError, match="truncated"):
        ev.evaluate_skill(cfg)
    after = {p.name: p.read_bytes() for p in (tmp_path / "eval").iterdir()}
    assert after == before


def test_out_pointing_at_a_file_is_one_line(tmp_path, checkpoint, capsys):
    (tmp_path / "eval").write_text("my notes")
    code, err, _ = _eval_cli(tmp_path, checkpoint, capsys)
    assert code == 2 and len(err.splitlines()) == 1 and "is a file" in err
    assert (tmp_path / "eval").read_text() == "my notes"


def _flaky(tmp_path, checkpoint) -> ev.SkillEvalConfig:
    return ev.SkillEvalConfig(
        checkpoint=str(checkpoint),
        episodes=6,
        out=str(tmp_path / "eval"),
        episode_fn="w2s_test_eval:flaky_eval",
    )


def test_episode_errors_are_not_failures_and_a_rerun_runs_them(
    tmp_path, checkpoint, monkeypatch
):
    cfg = _flaky(tmp_path, checkpoint)
    clean = ev.summarise([synthetic_eval(i) for i in ev._items(cfg)], cfg, "")
    monkeypatch.setenv("W2S_TEST_FLAKY", "1")
    first = ev.evaluate_skill(cfg)
    # Indices 0 and 3 raised, for both policies: errors, not in the rates.
    for name in ("learnt", "oracle"):
        assert first[name]["errors"] == 2 and first[name]["episodes"] == 4
        assert "error" not in first[name]["failure_reasons"]
    rows = ev._read_results(tmp_path / "eval" / ev.RESULTS)
    assert sum(ev.is_error(r) for r in rows) == 4
    monkeypatch.delenv("W2S_TEST_FLAKY")
    again = ev.evaluate_skill(cfg)
    rows = ev._read_results(tmp_path / "eval" / ev.RESULTS)
    outcomes = [(r["index"], r["policy"]) for r in rows if not ev.is_error(r)]
    assert len(outcomes) == len(set(outcomes)) == 12  # each episode once
    for name in ("learnt", "oracle"):
        assert again[name]["errors"] == 0
        assert again[name] == clean[name]


def test_error_rows_of_an_earlier_version_are_rerun(tmp_path, checkpoint):
    # Before the "error" flag, an error was a failure whose reason starts "error:".
    cfg = _flaky(tmp_path, checkpoint)
    ev.evaluate_skill(cfg)
    results = tmp_path / "eval" / ev.RESULTS
    rows = ev._read_results(results)
    rows[0].update(success=False, failure_reason="error: ValueError: broken")
    results.write_text("".join(json.dumps(r) + "\n" for r in rows))
    name = rows[0]["policy"]
    assert ev.summarise(rows, cfg, "")[name]["errors"] == 1
    again = ev.evaluate_skill(cfg)
    assert again[name]["errors"] == 0 and again[name]["episodes"] == 6
    clean = ev.summarise([synthetic_eval(i) for i in ev._items(cfg)], cfg, "")
    assert all(again[n] == clean[n] for n in ("learnt", "oracle", "paired"))


def test_cli_exits_1_while_episodes_end_in_errors(
    tmp_path, checkpoint, capsys, monkeypatch
):
    # The CLI runs the real episode function; stand a flaky one in for it.
    monkeypatch.setattr(ev, "run_eval_item", flaky_eval)
    monkeypatch.setenv("W2S_TEST_FLAKY", "1")
    code, err, _ = _eval_cli(tmp_path, checkpoint, capsys)
    assert code == 1 and "1 episodes ended in an error" in err
    monkeypatch.delenv("W2S_TEST_FLAKY")
    code, err, _ = _eval_cli(tmp_path, checkpoint, capsys)
    assert code == 0 and err == ""


@pytest.mark.slow
def test_eval_resumes_after_kill_9_without_loss_or_duplicates(tmp_path, checkpoint):
    """SIGKILL an evaluation at random moments; the resumed results equal a clean
    run's, each episode once."""
    cfg = ev.SkillEvalConfig(
        checkpoint=str(checkpoint),
        episodes=30,
        out=str(tmp_path / "eval"),
        episode_fn="w2s_test_eval:slow_eval",
    )
    script = (
        "from w2s_drake.evaluation import skill_evaluation as ev\n"
        f"ev.evaluate_skill(ev.SkillEvalConfig(checkpoint={cfg.checkpoint!r}, "
        f"episodes=30, out={cfg.out!r}, episode_fn={cfg.episode_fn!r}))\n"
    )
    here = str(Path(__file__).parent)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([here, *sys.path])}
    results = Path(cfg.out) / ev.RESULTS
    rng = np.random.default_rng(0)
    for _ in range(3):
        proc = subprocess.Popen([sys.executable, "-c", script], env=env)
        seen = len(ev._read_results(results))
        while proc.poll() is None and len(ev._read_results(results)) <= seen:
            time.sleep(0.01)
        time.sleep(float(rng.uniform(0.0, 0.3)))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert 0 < len(ev._read_results(results)) < 60, "no kill landed mid-run"
    summary = ev.evaluate_skill(cfg)
    rows = ev._read_results(results)
    keys = [(r["index"], r["policy"]) for r in rows]
    assert len(keys) == len(set(keys)) == 60
    clean = ev.summarise([synthetic_eval(i) for i in ev._items(cfg)], cfg, "")
    assert all(summary[n] == clean[n] for n in ("learnt", "oracle", "paired"))
