"""Replaying and filming an evaluation's episodes from its directory (synthetic
episodes; the real replay is a slow test); the evaluation bench's bookkeeping."""

import json
from pathlib import Path

import pytest
from w2s_test_methods import tiny_affordance_checkpoint

from w2s_drake import MODELS_DIR
from w2s_drake.cli.main import main
from w2s_drake.evaluation import method_evaluation as me
from w2s_drake.evaluation import method_videos as mv
from w2s_drake.evaluation.benchmarks import evaluation_throughput
from w2s_drake.pipeline import PipelineConfig

SKILL = str(MODELS_DIR / "skills" / "grasp_cpu")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A finished synthetic evaluation: naive and ours, env types 3 and 6."""
    root = tmp_path_factory.mktemp("run")
    config = me.EvaluationConfig(
        methods=["naive", "affordance"],
        env_types=[1, 3, 6],
        seeds=[0, 1],
        episodes=8,
        out=str(root / "ev"),
        pipeline=PipelineConfig(
            skill=SKILL, affordance=tiny_affordance_checkpoint(root / "aff")
        ),
        worker_fn="w2s_test_methods:synthetic_episode",
    )
    me.evaluate(config)
    return Path(config.out)


def test_any_result_replays_as_a_video_with_one_command(run, tmp_path, capsys):
    video = tmp_path / "v" / "replay.mp4"
    key = "affordance/env3/seed1/ep2"
    argv = ["evaluate", "--replay", str(run), "--key", key, "--video", str(video)]
    assert main(argv + ["--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    recorded = next(
        json.loads(line)
        for line in (run / me.RESULTS).read_text().splitlines()
        if json.loads(line)["key"] == key
    )
    assert report["same"] and report["recorded"] == recorded["outcome"]
    assert video.is_file() and video.with_suffix(".result.json").is_file()
    assert json.loads(video.with_suffix(".result.json").read_text())["key"] == key


def test_a_key_not_in_the_results_is_refused(run, tmp_path, capsys):
    argv = ["evaluate", "--replay", str(run), "--key", "naive/env2/seed0/ep0"]
    assert main(argv + ["--video", str(tmp_path / "v.mp4")]) == 2
    err = capsys.readouterr().err
    assert "no result 'naive/env2/seed0/ep0'" in err and "keys look like" in err
    argv = ["evaluate", "--replay", str(run), "--key", "naive-3-0", "--video", "v.mp4"]
    assert main(argv) == 2
    assert "write method/envE/seedS/epK" in capsys.readouterr().err


def test_film_takes_a_success_and_a_failure_per_method_in_env_types_3_and_6(run):
    index = mv.film(run)
    groups = {
        (e["key"].split("/")[0], e["key"].split("/")[1], e["kind"]) for e in index
    }
    assert groups == {
        (m, env, kind)
        for m in ("naive", "affordance")
        for env in ("env3", "env6")
        for kind in ("success", "failure")
    }
    assert len(index) == 8
    for entry in index:
        assert (run / entry["video"]).is_file()
        assert entry["recorded"] == entry["replayed"] != "no_scene"
        assert (entry["kind"] == "success") == (entry["recorded"] == "success")
    assert json.loads((run / mv.VIDEOS / mv.INDEX).read_text()) == index


def test_the_evaluation_bench_counts_episodes_per_minute(tmp_path):
    config = me.EvaluationConfig(
        methods=["naive"],
        env_types=[3, 6],
        seeds=[0],
        episodes=2,
        out=str(tmp_path / "ev"),
        pipeline=PipelineConfig(skill=SKILL),
        worker_fn="w2s_test_methods:synthetic_episode",
    )
    figures = evaluation_throughput(config)
    assert figures["evaluation_bench_episodes"] == 4
    assert figures["evaluation_episodes_per_min_1workers"] > 0
    assert figures["evaluation_bench_methods"] == "naive"
