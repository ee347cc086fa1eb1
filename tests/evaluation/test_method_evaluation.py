"""The method evaluation's bookkeeping on synthetic episodes: resumable after
kill -9 with nothing lost or duplicated, changed settings refused, errors rerun;
the same scene for every method; the method registry."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from w2s_test_methods import tiny_affordance_checkpoint

from w2s_drake import MODELS_DIR
from w2s_drake.cli import evaluate as evaluate_cli
from w2s_drake.cli.main import main
from w2s_drake.evaluation import method_episode as mep
from w2s_drake.evaluation import method_evaluation as me
from w2s_drake.evaluation.methods import METHODS, NOT_BUILT, get_method, parse_methods
from w2s_drake.pipeline import PipelineConfig
from w2s_drake.planning.planner_config import PlannerConfig

SKILL = str(MODELS_DIR / "skills" / "grasp_cpu")
HERE = Path(__file__).parent


@pytest.fixture(scope="module")
def affordance(tmp_path_factory):
    return tiny_affordance_checkpoint(tmp_path_factory.mktemp("aff") / "grasp")


def config(out, affordance, **kw):
    base = dict(
        methods=["naive", "affordance"],
        env_types=[3, 6],
        seeds=[0, 1],
        episodes=2,
        out=str(out),
        pipeline=PipelineConfig(skill=SKILL, affordance=affordance),
        worker_fn="w2s_test_methods:synthetic_episode",
    )
    return me.EvaluationConfig(**{**base, **kw})


def keys_of(path):
    return [json.loads(line)["key"] for line in Path(path).read_text().splitlines()]


def test_a_run_records_every_key_once_and_a_torn_last_line_is_run_again(
    tmp_path, affordance
):
    cfg = config(tmp_path / "ev", affordance)
    report = me.evaluate(cfg)
    expected = {item.key for item in me.work_items(cfg)}
    results = tmp_path / "ev" / me.RESULTS
    assert sorted(keys_of(results)) == sorted(expected) and report["ran"] == 16
    # A kill mid-write: the last line torn.
    text = results.read_text()
    lines = text.splitlines()
    torn_key = json.loads(lines[-1])["key"]
    results.write_text("\n".join(lines[:-1]) + "\n" + lines[-1][:25])
    report = me.evaluate(cfg)
    assert report["repaired"] and report["ran"] == 1
    keys = keys_of(results)
    assert sorted(keys) == sorted(expected) and keys[-1] == torn_key
    assert results.read_text() == text  # the same rows, byte for byte
    assert me.evaluate(cfg)["ran"] == 0


def test_resume_after_kill_9_loses_and_duplicates_nothing(tmp_path, affordance):
    out = tmp_path / "ev"
    argv = ["evaluate", "--methods", "naive", "--env-types", "1-6", "--seeds", "0-1"]
    argv += ["--episodes", "3", "--out", str(out), "--skill", SKILL, "--no-progress"]
    argv += ["--worker-fn", "w2s_test_methods:slow_episode"]
    code = f"import sys; from w2s_drake.cli.main import main; sys.exit(main({argv!r}))"
    env = dict(os.environ, W2S_TEST_SLEEP="0.2")
    env["PYTHONPATH"] = os.pathsep.join([str(HERE.parents[1]), str(HERE)])
    proc = subprocess.Popen([sys.executable, "-c", code], env=env)
    results = out / me.RESULTS
    deadline = time.monotonic() + 600  # a busy machine starts slowly
    while time.monotonic() < deadline and proc.poll() is None:
        if results.is_file() and len(results.read_text().splitlines()) >= 5:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    before = keys_of(results)
    assert 5 <= len(before) < 36 and len(set(before)) == len(before)
    with results.open("a") as f:
        f.write('{"key": "naive/env6/seed1/ep2", "succ')  # torn as a kill leaves it
    assert main(argv) == 0
    after = keys_of(results)
    assert after[: len(before)] == before  # nothing recorded was lost or redone
    assert len(after) == len(set(after)) == 36


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(seed=1), "seed 0 -> 1"),
        (dict(split="val"), "split 'test' -> 'val'"),
        (dict(worker_fn="w2s_test_methods:slow_episode"), "worker_fn"),
        ("planner", "pipeline.planner"),
        ("gripper", "pipeline.gripper_logit_offset"),
        ("weights", "affordance_weights_sha256"),
    ],
)
def test_changed_settings_are_refused(tmp_path, affordance, change, message):
    out = tmp_path / "ev"
    me.evaluate(config(out, affordance, episodes=1, seeds=[0]))
    before = (out / me.RESULTS).read_text()
    if change == "planner":
        # The clock-free budget instead of the default 1 s of wall time (these
        # synthetic episodes plan nothing: only the recorded settings differ).
        pipeline = PipelineConfig(skill=SKILL, affordance=affordance)
        pipeline.planner = PlannerConfig(time_limit=math.inf, max_iterations=500)
        new = config(out, affordance, pipeline=pipeline)
    elif change == "gripper":
        pipeline = PipelineConfig(
            skill=SKILL, affordance=affordance, gripper_logit_offset=0.0
        )
        new = config(out, affordance, pipeline=pipeline)
    elif change == "weights":
        # Other weights of the same network.
        from safetensors.torch import load_file, save_file

        from w2s_drake.learning import checkpoint as ckpt

        new = config(out, tiny_affordance_checkpoint(tmp_path / "other"))
        weights = str(Path(new.pipeline.affordance) / ckpt.BEST_WEIGHTS)
        tensors = load_file(weights)
        name = next(iter(tensors))
        tensors[name] = tensors[name] + 1
        save_file(tensors, weights)
    else:
        new = config(out, affordance, **change)
    with pytest.raises(
        ValueError, match="holds an evaluation with other settings"
    ) as e:
        me.evaluate(new)
    assert message in str(e.value) and "\n" not in str(e.value)
    assert (out / me.RESULTS).read_text() == before


def test_a_larger_grid_and_other_workers_extend_the_run(tmp_path, affordance):
    from w2s_drake.executor import ExecutorConfig

    out = tmp_path / "ev"
    me.evaluate(config(out, affordance, methods=["naive"], episodes=1))
    executor = ExecutorConfig(workers=2)
    report = me.evaluate(config(out, affordance, episodes=2, executor=executor))
    assert report["ran"] == 16 - 4
    saved = me.read_run_config(out)
    assert saved.methods == ["naive", "affordance"] and saved.affordance_weights_sha256
    # A naive-only rerun keeps the digest: other affordance weights stay refused.
    me.evaluate(config(out, affordance, methods=["naive"], episodes=2))
    assert me.read_run_config(out).affordance_weights_sha256


def test_errors_are_not_outcomes_and_a_rerun_runs_them(
    tmp_path, affordance, monkeypatch
):
    cfg = config(
        tmp_path / "ev", affordance, worker_fn="w2s_test_methods:flaky_episode"
    )
    monkeypatch.setenv("W2S_TEST_FLAKY", "1")
    report = me.evaluate(cfg)
    assert len(report["errors"]) == 8  # episode 0 of each method, env and seed
    assert "RuntimeError: simulator crashed on" in next(iter(report["errors"].values()))
    assert report["summary"]["errors"] == 8
    monkeypatch.delenv("W2S_TEST_FLAKY")
    report = me.evaluate(cfg)
    assert report["ran"] == 8 and not report["errors"]
    assert report["summary"]["errors"] == 0


def test_no_scene_is_recorded_the_same_for_every_method(tmp_path, affordance):
    cfg = config(tmp_path / "ev", affordance, episodes=40, seeds=[0], env_types=[3])
    me.evaluate(cfg)
    rows = [json.loads(line) for line in open(Path(cfg.out) / me.RESULTS)]
    by_scene = {}
    for r in rows:
        by_scene.setdefault((r["env_type"], r["seed"], r["episode"]), set()).add(
            (r["outcome"] == "no_scene", r["scene_seed"])
        )
    assert all(len(v) == 1 for v in by_scene.values())
    assert any(no for v in by_scene.values() for no, _ in v)  # the test can fail


def test_every_method_gets_the_same_scene_seed_and_scene_file(tmp_path, affordance):
    cfg = config(tmp_path / "ev", affordance, methods=list(METHODS))
    items = me.work_items(cfg)
    by_scene = {}
    for item in items:
        by_scene.setdefault((item.env_type, item.seed, item.episode), []).append(item)
    assert len(by_scene) == 8
    assert all(len(v) == len(METHODS) for v in by_scene.values())
    for group in by_scene.values():
        assert len({(i.scene_seed, i.scenes_dir) for i in group}) == 1
        assert {i.method for i in group} == set(METHODS)
        by_method = {i.method: i.pipeline for i in group}
        assert by_method["affordance-privileged"].privileged_geometry
        assert not by_method["affordance"].privileged_geometry
        assert by_method["cvae"].chooser == "cvae"
        assert Path(by_method["cvae"].cvae).is_absolute()
    assert len({i.scene_seed for i in items}) == 8
    # The scene seed does not depend on the grid.
    assert (
        mep.scene_seed(0, 3, 1, 1) == me.method_item(cfg, "naive", 3, 1, 1).scene_seed
    )
    assert mep.scene_seed(0, 3, 1, 1) != mep.scene_seed(1, 3, 1, 1)


def test_a_scene_is_generated_once_and_read_by_every_method(
    tmp_path, affordance, monkeypatch
):
    from pydrake.common.schema import Transform
    from pydrake.math import RigidTransform

    from w2s_drake.scenes import spec as sp
    from w2s_drake.scenes.generator import GenerationError

    cfg = config(tmp_path / "ev", affordance, methods=list(METHODS))
    calls = []

    def generate(scenario):  # stands in for the generator (tested in scenes/)
        calls.append((scenario.env_type, scenario.seed))
        if scenario.env_type == 6:
            raise GenerationError("no valid scene after 3 attempts")
        x = 0.5 + (scenario.seed % 1000) * 1e-5  # a scene of this seed
        target = sp.SceneObject(
            name="target",
            shape=sp.Box(size=[0.05, 0.05, 0.06]),
            X_WO=Transform(RigidTransform([x, 0.0, 0.03])),
        )
        return sp.SceneSpec(env_type=3, task="grasp", seed=scenario.seed, target=target)

    monkeypatch.setattr(mep, "scenario_scene", generate)
    items = [i for i in me.work_items(cfg) if (i.seed, i.episode) == (0, 0)]
    digests = {}
    for item in items:
        if item.env_type == 3:
            found = mep.episode_scene(item)
            digests[item.method] = found.sha256
            assert found.scene.seed == item.scene_seed and found.held is None
        else:
            with pytest.raises(GenerationError, match="no valid scene after 3"):
                mep.episode_scene(item)
    assert len(set(digests.values())) == 1 and len(digests) == len(METHODS)
    # Env type 3 generated once, env type 6 tried once (its reason kept, reread).
    assert sorted(e for e, _ in calls) == [3, 6]
    row = mep.run_evaluation_item(items[-1])
    assert row["outcome"] == "no_scene" and "no valid scene" in row["failure_reason"]
    assert row["key"] == "affordance-privileged/env6/seed0/ep0"


def test_the_registry_maps_a_name_to_a_start_chooser_and_config():
    base = PipelineConfig(starts=5)
    config = get_method("affordance-privileged").pipeline_config(base)
    assert config.chooser == "affordance" and config.privileged_geometry
    assert config.starts == 5 and base.chooser == "affordance"
    assert not base.privileged_geometry and config.planner is not base.planner
    assert get_method("naive").pipeline_config(base).chooser == "naive"
    assert evaluate_cli.METHOD_NAMES == tuple(METHODS)
    cvae = get_method("cvae")
    assert cvae.needs_cvae and not cvae.needs_affordance
    assert cvae.pipeline_config(base).chooser == "cvae"
    assert parse_methods("naive,cvae") == ["naive", "cvae"]
    assert parse_methods("naive,bc-ee,bc-joint") == ["naive", "bc-ee", "bc-joint"]
    assert get_method("bc-joint").pipeline_config(base).chooser == "bc-joint"
    assert get_method("bc-ee").figures == ("fig2_end_to_end",)
    with pytest.raises(ValueError, match="'ablations': the affordance ablations"):
        parse_methods("naive,ablations")
    assert parse_methods("bc2-ee,bc2-joint") == ["bc2-ee", "bc2-joint"]
    assert get_method("bc2-joint").pipeline_config(base).chooser == "bc2-joint"
    with pytest.raises(ValueError, match="unknown method 'best'"):
        get_method("best")
    assert parse_methods("naive, naive,affordance") == ["naive", "affordance"]
    assert not {"cvae", "bc2-ee", "bc2-joint", "bc-ee", "bc-joint"} & set(NOT_BUILT)


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["--methods", "bc-ee", "--bc-ee", "/nonexistent"],
            "no end-to-end policy at /nonexistent for bc-ee",
        ),
        (["--env-types", "7"], "env_types: [7]"),
        (["--seeds", "a-b"], "--seeds 'a-b'"),
        (["--task", "pick"], "task: 'pick' not in"),
        (["--affordance", "/nonexistent"], "no grasp affordance model at /nonexistent"),
        (
            ["--methods", "bc2-joint", "--bc2-joint", "/nonexistent"],
            "no BC2 policy at /nonexistent for bc2-joint",
        ),
        (["--replay", "x"], "--replay needs --key and --video"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, message):
    code = main(["evaluate", "--out", str(tmp_path / "ev"), "--skill", SKILL] + argv)
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and message in err, err
    assert not (tmp_path / "ev" / me.RESULTS).exists()
