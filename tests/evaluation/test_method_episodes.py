"""The method evaluation end to end on real episodes (slow): the shipped skill, the
naive method and ours with a tiny untrained affordance model, one generated scene;
the same for place, holding the object; the replay of a result; the quick
evaluation bench."""

import json
from pathlib import Path

import pytest
from w2s_test_methods import tiny_affordance_checkpoint
from w2s_test_place import held_box, place_scene

from w2s_drake import MODELS_DIR
from w2s_drake.cli.main import main
from w2s_drake.evaluation import method_episode as mep
from w2s_drake.evaluation import method_evaluation as me
from w2s_drake.evaluation.method_summary import OUTCOMES

SKILL = str(MODELS_DIR / "skills" / "grasp_cpu")


@pytest.mark.slow
def test_two_methods_run_the_same_scene_and_a_result_replays(tmp_path, capsys):
    out = tmp_path / "ev"
    affordance = tiny_affordance_checkpoint(tmp_path / "aff")
    argv = ["evaluate", "--methods", "naive,affordance", "--env-types", "3"]
    argv += ["--seeds", "0", "--episodes", "1", "--out", str(out), "--skill", SKILL]
    argv += ["--affordance", affordance, "--no-progress"]
    assert main(argv) == 0
    rows = [json.loads(line) for line in (out / me.RESULTS).read_text().splitlines()]
    assert sorted(r["key"] for r in rows) == [
        "affordance/env3/seed0/ep0",
        "naive/env3/seed0/ep0",
    ]
    # One scene file, read by both methods; the same episode seed.
    assert len({(r["scene_sha256"], r["scene_seed"]) for r in rows}) == 1
    assert len(list((out / me.SCENES).iterdir())) == 1
    for r in rows:
        assert r["outcome"] in OUTCOMES, r["failure_reason"]
        assert r["result"]["wall_s"] and r["target"]
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["methods"]) == {"naive", "affordance"}
    assert (out / "plots" / "fig3_baselines.png").is_file()
    capsys.readouterr()
    # A rerun runs nothing.
    assert main(argv + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["ran"] == 0
    # The naive result replays as a video from the directory alone.
    naive = next(r for r in rows if r["method"] == "naive")
    video = tmp_path / "naive.mp4"
    code = main(
        ["evaluate", "--replay", str(out), "--key", naive["key"], "--video", str(video)]
    )
    assert code in (0, 1)  # 1: the replay's outcome differed (wall-clock limits)
    assert video.is_file() == (naive["result"]["q_start"] is not None)


@pytest.mark.slow
def test_a_place_evaluation_runs_both_methods_holding_the_object(
    tmp_path, capsys, monkeypatch
):
    # The hand-made place scene and its grasp stand in for the generator's (its
    # place oracle check, ~85 CPU s a scene, is tested in tests/oracles); the
    # evaluation, the shipped place skill and the pipeline run as deployed.
    monkeypatch.setattr(
        mep,
        "scenario_place_scene",
        lambda scenario: (place_scene(scenario.env_type, scenario.seed), held_box()),
    )
    out = tmp_path / "ev"
    affordance = tiny_affordance_checkpoint(tmp_path / "aff", task="place")
    argv = ["evaluate", "--task", "place", "--methods", "naive,affordance"]
    argv += ["--env-types", "1", "--seeds", "0", "--episodes", "1", "--out", str(out)]
    argv += ["--affordance", affordance, "--no-progress"]
    assert main(argv) == 0
    rows = [json.loads(line) for line in (out / me.RESULTS).read_text().splitlines()]
    assert sorted(r["key"] for r in rows) == [
        "affordance/env1/seed0/ep0",
        "naive/env1/seed0/ep0",
    ]
    # One scene and one held grasp, read by both methods; the same episode seed.
    assert len({(r["scene_sha256"], r["scene_seed"]) for r in rows}) == 1
    assert sorted(p.name for p in (out / me.SCENES).iterdir()) == [
        "env1_seed0_ep0.held.json",
        "env1_seed0_ep0.yaml",
    ]
    for r in rows:
        assert r["task"] == "place" and r["outcome"] in OUTCOMES, r["failure_reason"]
        assert r["result"]["wall_s"] and r["result"]["observed_target_points"] > 0
    ours = next(r for r in rows if r["method"] == "affordance")["result"]
    assert ours["optimiser"] is None or ours["optimiser"]["cost_evaluations"] > 0
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["methods"]) == {"naive", "affordance"}
    assert (out / "plots" / "success_by_env_type.png").is_file()
    assert me.read_run_config(out).pipeline.skill.endswith("place_cpu")
    capsys.readouterr()
    assert main(argv + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["ran"] == 0
    # The naive result replays from the directory alone (the held grasp cached).
    naive = next(r for r in rows if r["method"] == "naive")
    video = tmp_path / "naive_place.mp4"
    code = main(
        ["evaluate", "--replay", str(out), "--key", naive["key"], "--video", str(video)]
    )
    assert code in (0, 1)  # 1: the replay's outcome differed (wall-clock limits)
    assert video.is_file() == (naive["result"]["q_start"] is not None)


@pytest.mark.slow
def test_the_quick_evaluation_bench_runs_with_two_workers():
    from w2s_drake.evaluation.benchmarks import run_evaluation

    figures = run_evaluation(quick=True)
    assert figures["evaluation_bench_episodes"] == 2
    assert figures["evaluation_bench_errors"] == 0
    assert figures["evaluation_episodes_per_min_2workers"] > 0
    assert Path(SKILL).is_dir()
