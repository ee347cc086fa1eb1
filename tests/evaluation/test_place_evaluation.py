"""The method evaluation of place (fast): the config and its YAML round trip, the
methods that cannot place refused in one line naming what they lack, the shipped
place skill checked and the missing place affordance model refused, the place
scene and its held object generated once and read by every method, and the grid's
bookkeeping on synthetic place episodes. The real place episodes are a slow test
(test_method_episodes.py)."""

import json
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.yaml import yaml_dump_typed
from w2s_test_methods import tiny_affordance_checkpoint
from w2s_test_place import held_box, place_scene

from w2s_drake import MODELS_DIR
from w2s_drake.cli.main import main
from w2s_drake.evaluation import method_episode as mep
from w2s_drake.evaluation import method_evaluation as me
from w2s_drake.evaluation import methods
from w2s_drake.fileio import load_yaml_typed
from w2s_drake.pipeline import PLACE_CHOOSERS, PipelineConfig, shipped_models
from w2s_drake.scenes.generator import GenerationError

PLACE_SKILL = str(MODELS_DIR / "skills" / "place_cpu")
GRASP_SKILL = str(MODELS_DIR / "skills" / "grasp_cpu")


@pytest.fixture(scope="module")
def place_affordance(tmp_path_factory):
    return tiny_affordance_checkpoint(tmp_path_factory.mktemp("aff") / "p", "place")


def place_config(out, **kw):
    base = dict(
        task="place",
        methods=["naive", "affordance"],
        env_types=[1, 4],
        seeds=[0, 1],
        episodes=2,
        out=str(out),
        pipeline=PipelineConfig.for_task("place", skill=PLACE_SKILL),
        worker_fn="w2s_test_methods:synthetic_episode",
    )
    return me.EvaluationConfig(**{**base, **kw})


def test_a_place_config_round_trips_and_names_the_place_models(tmp_path):
    config = place_config(tmp_path / "ev")
    again = load_yaml_typed(me.EvaluationConfig, text=yaml_dump_typed(config))
    assert again == config and again.pipeline.task == "place"
    default = PipelineConfig.for_task("place")
    assert default.skill == "models/skills/place_cpu"
    assert default.affordance == "models/affordance/place_cpu"
    # The grasp defaults are the shipped grasp models, named once.
    assert PipelineConfig.for_task("grasp") == PipelineConfig()
    assert shipped_models("grasp")["cvae"] == PipelineConfig().cvae
    with pytest.raises(ValueError, match="pipeline.task: 'grasp', the run's task"):
        place_config(tmp_path / "ev", pipeline=PipelineConfig())
    # The same scene seeds for both tasks; the items carry the task.
    items = me.work_items(config)
    assert {i.task for i in items} == {"place"}
    assert {i.pipeline.task for i in items} == {"place"}
    grasp = me.EvaluationConfig(
        methods=["naive"], env_types=[1], seeds=[0], episodes=1, out=str(tmp_path)
    )
    assert me.work_items(grasp)[0].scene_seed == mep.scene_seed(0, 1, 0, 0)


def test_every_method_that_cannot_place_is_named_with_what_it_lacks():
    refused = [n for n, m in methods.METHODS.items() if m.missing_for("place")]
    assert set(refused) == {"cvae", "bc2-ee", "bc2-joint", "bc-ee", "bc-joint"}
    assert set(methods.PLACE_MISSING) == {
        m.chooser for m in methods.METHODS.values() if m.chooser not in PLACE_CHOOSERS
    }
    assert all(not m.missing_for("grasp") for m in methods.METHODS.values())
    with pytest.raises(ValueError) as e:
        methods.check_task(["naive", "cvae", "bc-joint"], "place")
    message = str(e.value)
    assert "\n" not in message and "'naive'" not in message.split("(methods")[0]
    assert "method 'cvae' cannot run place yet: needs a place CVAE" in message
    assert "method 'bc-joint' cannot run place yet: needs end-to-end place" in message
    assert "methods that run place: naive, affordance, affordance-privileged" in message
    methods.check_task(["naive", "affordance-privileged"], "place")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--methods", "naive,cvae"], "method 'cvae' cannot run place yet"),
        (["--methods", "bc2-ee"], "needs a place BC2-EE policy"),
        (["--methods", "bc2-joint"], "needs a place BC2-joint policy"),
        (["--methods", "bc-ee"], "a BC-EE policy trained on them"),
        (["--methods", "bc-joint"], "a BC-joint policy trained on them"),
        (
            [],  # the default methods: ours needs the place model
            "no place affordance model at models/affordance/place_cpu for "
            "affordance, affordance-privileged (none is shipped yet",
        ),
        (
            ["--methods", "naive", "--skill", GRASP_SKILL],
            "is a grasp skill (config.yaml task), not place",
        ),
    ],
)
def test_place_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, message):
    code = main(["evaluate", "--task", "place", "--out", str(tmp_path / "ev")] + argv)
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and message in err, err
    assert not (tmp_path / "ev").exists()


def test_an_ablation_with_a_grasp_checkpoint_is_refused_for_place(
    tmp_path, monkeypatch
):
    grasp_model = tiny_affordance_checkpoint(tmp_path / "grasp_aff")
    ablation = methods.Method(
        name="ablation-test",
        label="an ablation",
        chooser="affordance",
        affordance=grasp_model,
    )
    monkeypatch.setitem(methods.METHODS, ablation.name, ablation)
    config = place_config(tmp_path / "ev", methods=["naive", ablation.name])
    with pytest.raises(ValueError) as e:
        me.evaluate(config)
    assert str(e.value) == (
        f"{grasp_model}: is a grasp affordance model, not place (for ablation-test; "
        "train one: w2s train-affordance --task place)"
    )
    assert not (tmp_path / "ev").exists()


def test_the_shipped_place_skill_is_checked_and_its_digest_kept(
    tmp_path, place_affordance
):
    config = place_config(
        tmp_path / "ev",
        pipeline=PipelineConfig.for_task("place", affordance=place_affordance),
    )
    checked = me.check_models(config)
    # Found from any working directory; the place skill's gripper offset resolved.
    assert Path(checked.pipeline.skill).resolve() == Path(PLACE_SKILL).resolve()
    assert checked.pipeline.gripper_logit_offset is not None
    assert checked.skill_weights_sha256 and checked.affordance_weights_sha256
    grasp_aff = tiny_affordance_checkpoint(tmp_path / "grasp_aff")
    with pytest.raises(ValueError, match="is a grasp affordance model, not place"):
        me.check_models(
            place_config(
                tmp_path / "ev",
                pipeline=PipelineConfig.for_task("place", affordance=grasp_aff),
            )
        )


def test_a_place_scene_and_its_held_object_are_generated_once_for_every_method(
    tmp_path, monkeypatch
):
    calls = []

    def generate(scenario):  # stands in for the place generator and oracle check
        calls.append((scenario.env_type, scenario.seed, scenario.pipeline.task))
        if scenario.env_type == 4:
            raise GenerationError("no scene passed the place oracle's check")
        return place_scene(scenario.env_type, scenario.seed), held_box()

    monkeypatch.setattr(mep, "scenario_place_scene", generate)
    config = place_config(tmp_path / "ev", methods=["naive", "affordance"])
    items = [i for i in me.work_items(config) if (i.seed, i.episode) == (0, 0)]
    found = {}
    for item in items:
        if item.env_type == 1:
            found[item.method] = mep.episode_scene(item)
        else:
            with pytest.raises(GenerationError, match="place oracle's check"):
                mep.episode_scene(item)
    assert sorted(e for e, _, _ in calls) == [1, 4]
    assert {t for _, _, t in calls} == {"place"}
    assert len({f.sha256 for f in found.values()}) == 1
    expected = held_box()
    for f in found.values():
        assert f.scene.task == "place" and f.scene.seed == items[0].scene_seed
        assert f.held.X_EO.IsNearlyEqualTo(expected.X_EO, 1e-12)
        assert f.held.width == expected.width
        np.testing.assert_array_equal(f.held.points_O, expected.points_O)
        assert f.held.geometry == expected.geometry
    scenes = Path(items[0].scenes_dir)
    assert sorted(p.name for p in scenes.iterdir()) == [
        "env1_seed0_ep0.held.json",
        "env1_seed0_ep0.yaml",
        "env4_seed0_ep0.txt",
    ]
    # A scene file without its held object's (a kill between the two writes of
    # another run) is made again, with both.
    (scenes / "env1_seed0_ep0.held.json").unlink()
    again = mep.episode_scene(items[0])
    assert again.sha256 == found["naive"].sha256 and len(calls) == 3
    row = mep.run_evaluation_item(next(i for i in items if i.env_type == 4))
    assert row["outcome"] == "no_scene" and row["task"] == "place"


def test_a_place_grid_runs_and_resumes_like_grasp(tmp_path, place_affordance):
    pipeline = PipelineConfig.for_task(
        "place", skill=PLACE_SKILL, affordance=place_affordance
    )
    config = place_config(tmp_path / "ev", pipeline=pipeline)
    report = me.evaluate(config)
    assert report["ran"] == 16 and not report["errors"]
    rows = [json.loads(line) for line in (tmp_path / "ev" / me.RESULTS).open()]
    assert {r["task"] for r in rows} == {"place"}
    assert set(report["summary"]["methods"]) == {"naive", "affordance"}
    assert (tmp_path / "ev" / "plots" / "success_by_env_type.png").is_file()
    assert me.read_run_config(tmp_path / "ev").task == "place"
    assert me.evaluate(config)["ran"] == 0
    # A grasp run in the same directory is refused.
    grasp = me.EvaluationConfig(
        methods=["naive"],
        env_types=[1],
        seeds=[0],
        episodes=1,
        out=str(tmp_path / "ev"),
        pipeline=PipelineConfig(skill=GRASP_SKILL),
        worker_fn="w2s_test_methods:synthetic_episode",
    )
    with pytest.raises(ValueError, match="task 'place' -> 'grasp'"):
        me.evaluate(grasp)
