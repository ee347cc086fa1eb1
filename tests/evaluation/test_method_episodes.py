"""The method evaluation end to end on real episodes (slow): the shipped skill, the
naive method and ours with a tiny untrained affordance model, one generated scene;
the replay of a result; the quick evaluation bench."""

import json
from pathlib import Path

import pytest
from w2s_test_methods import tiny_affordance_checkpoint

from w2s_drake import MODELS_DIR
from w2s_drake.cli.main import main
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
def test_the_quick_evaluation_bench_runs_with_two_workers():
    from w2s_drake.evaluation.benchmarks import run_evaluation

    figures = run_evaluation(quick=True)
    assert figures["evaluation_bench_episodes"] == 2
    assert figures["evaluation_bench_errors"] == 0
    assert figures["evaluation_episodes_per_min_2workers"] > 0
    assert Path(SKILL).is_dir()
