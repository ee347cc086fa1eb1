"""Rollout runs: scenes evenly over env types, outcomes and errors, resume after an
interruption, refused resumes, the skill checked before any scene."""

import dataclasses as dc
import json

import numpy as np
import pytest
from w2s_test_rollouts import tiny_skill

from w2s_drake.affordance.rollout_run import (
    RolloutRunConfig,
    parse_env_types,
    run_rollouts,
    scene_specs,
)
from w2s_drake.cli.main import main
from w2s_drake.datasets.rollout_dataset import RolloutDataset

FN = "w2s_test_rollouts:mixed_scene"


@pytest.fixture(scope="module")
def skill(tmp_path_factory):
    return tiny_skill(tmp_path_factory.mktemp("skill"))


def config(tmp_path, skill, **kw):
    kw = {"scenes": 9, "starts_per_scene": 3, "away_per_scene": 1, **kw}
    return RolloutRunConfig(
        skill=str(skill), out=str(tmp_path / "ro"), worker_fn=FN, **kw
    )


def contents(root) -> dict:
    ds = RolloutDataset(root)
    ds.check_layout()
    return {
        r.index: (r.seed, r.env_type, r.q.tobytes(), r.success.tobytes()) for r in ds
    }


def test_scenes_go_evenly_over_the_env_types_with_their_own_seeds(tmp_path, skill):
    specs = scene_specs(config(tmp_path, skill, scenes=12, env_types=[1, 2, 3]))
    assert [s.env_type for s in specs] == [1, 2, 3] * 4
    assert len({s.seed for s in specs}) == 12
    assert parse_env_types("1-3,5") == [1, 2, 3, 5]
    with pytest.raises(ValueError, match="--env-types"):
        parse_env_types("one")


def test_a_run_records_scenes_failures_and_counts(tmp_path, skill):
    summary = run_rollouts(config(tmp_path, skill))
    assert summary["complete"] and summary["errors"] == {}
    ds = RolloutDataset(tmp_path / "ro")
    assert ds.indices == [0, 1, 3, 4, 6, 7]  # every third scene had no start
    manifest = ds.manifest
    assert [f["index"] for f in manifest["failed"]] == [2, 5, 8]
    assert manifest["failed"][0]["reason"].startswith("NoStartError")
    counts = manifest["counts"]
    assert counts["scenes"] == 6 and counts["rollouts"] == 6 * 4
    assert counts["simulated"] == 6 * 3
    successes = sum(int(r.success.sum()) for r in ds)
    assert counts["successes"] == successes
    assert sum(v.get("failed_scenes", 0) for v in counts["by_env_type"].values()) == 3
    record = ds.load(0)
    assert record.looking_away.tolist() == [False] * 3 + [True]
    assert record.settings["starts"] == 3


def test_an_interrupted_run_resumes_to_the_same_dataset(tmp_path, skill, monkeypatch):
    cfg = config(tmp_path, skill)
    monkeypatch.setenv("W2S_TEST_STOP_AT", "4")
    with pytest.raises(KeyboardInterrupt):
        run_rollouts(cfg)
    partial = RolloutDataset(tmp_path / "ro")
    assert 0 < len(partial) < 6 and not partial.manifest["complete"]
    monkeypatch.delenv("W2S_TEST_STOP_AT")
    summary = run_rollouts(cfg)
    assert summary["complete"] and summary["ran"] < 9
    fresh = dc.replace(cfg, out=str(tmp_path / "fresh"))
    run_rollouts(fresh)
    assert contents(tmp_path / "ro") == contents(tmp_path / "fresh")


def test_a_worker_error_is_reported_not_recorded_and_retried(
    tmp_path, skill, monkeypatch
):
    cfg = config(tmp_path, skill)
    monkeypatch.setenv("W2S_TEST_RAISE_AT", "3")
    summary = run_rollouts(cfg)
    assert (
        list(summary["errors"]) == [3] and "a bug in the worker" in summary["errors"][3]
    )
    assert not summary["complete"] and 3 not in RolloutDataset(tmp_path / "ro").indices
    monkeypatch.delenv("W2S_TEST_RAISE_AT")
    again = run_rollouts(cfg)
    assert again["ran"] == 1 and again["complete"]


def test_other_settings_do_not_resume_a_run(tmp_path, skill):
    cfg = config(tmp_path, skill, scenes=3)
    run_rollouts(cfg)
    with pytest.raises(ValueError, match="starts_per_scene 3 -> 4"):
        run_rollouts(dc.replace(cfg, starts_per_scene=4))
    with pytest.raises(ValueError, match="would drop it"):
        run_rollouts(dc.replace(cfg, scenes=1))
    run_rollouts(dc.replace(cfg, scenes=5))  # more scenes extend the run
    assert RolloutDataset(tmp_path / "ro").manifest["counts"]["scenes"] >= 3


def test_bad_skills_and_settings_are_one_line_errors(tmp_path, skill, capsys):
    out = str(tmp_path / "ro")
    base = ["rollouts", "--task", "grasp", "--scenes", "2", "--out", out]
    assert main([*base, "--skill", str(tmp_path / "nope")]) == 2
    assert "no such checkpoint directory" in capsys.readouterr().err
    place = ["rollouts", "--task", "place", "--scenes", "2", "--out", out]
    assert main([*place, "--skill", str(skill)]) == 2
    assert "is a grasp skill (config.yaml task), not place" in capsys.readouterr().err
    assert main([*base, "--skill", str(skill), "--env-types", "7"]) == 2
    assert "env_types" in capsys.readouterr().err
    no_domain = tmp_path / "no_domain"
    no_domain.mkdir()
    for f in skill.iterdir():
        if f.name != "start_domain.json" and f.is_file():
            (no_domain / f.name).write_bytes(f.read_bytes())
    assert main([*base, "--skill", str(no_domain)]) == 2
    assert "measure the skill's start domain" in capsys.readouterr().err
    assert not (tmp_path / "ro").exists()  # nothing recorded


def test_the_cli_reports_the_counts(tmp_path, skill, capsys):
    args = ["rollouts", "--task", "grasp", "--skill", str(skill), "--scenes", "3"]
    args += ["--starts-per-scene", "2", "--out", str(tmp_path / "ro")]
    assert main([*args, "--worker-fn", FN, "--json", "--no-progress"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["scenes"] == 2 and summary["failed_scenes"] == 1
    assert np.isclose(
        summary["success_rate"], summary["successes"] / summary["simulated"]
    )
