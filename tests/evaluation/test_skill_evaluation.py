"""evaluate_skill: rates of the learnt skill and the oracle on the same episodes,
resumable results, summary and plot (synthetic episodes: bookkeeping only)."""

import json

import pytest
from w2s_test_eval import tiny_checkpoint

from w2s_drake.cli.main import main
from w2s_drake.datasets.demo_run import episode_seed
from w2s_drake.evaluation import skill_evaluation as ev

FN = "w2s_test_eval:synthetic_eval"


@pytest.fixture
def checkpoint(tmp_path):
    return tiny_checkpoint(tmp_path / "skill")


def config(tmp_path, checkpoint, **kw):
    kw.setdefault("episodes", 12)
    kw.setdefault("out", str(tmp_path / "eval"))
    return ev.SkillEvalConfig(task="grasp", checkpoint=checkpoint, episode_fn=FN, **kw)


def expected(n, modulus):
    return sum(episode_seed(0, i) % modulus != 0 for i in range(n))


def test_rates_are_those_of_the_episodes_for_both_policies(tmp_path, checkpoint):
    summary = ev.evaluate_skill(config(tmp_path, checkpoint, episodes=40))
    assert summary["learnt"]["episodes"] == summary["oracle"]["episodes"] == 40
    assert summary["learnt"]["succeeded"] == expected(40, 4)
    assert summary["oracle"]["succeeded"] == expected(40, 10)
    assert summary["oracle"]["success_rate"] == pytest.approx(expected(40, 10) / 40)
    per = summary["learnt"]["per_category"]
    assert set(per) == {"mug", "bolt"} and per["mug"][1] == per["bolt"][1] == 20
    paired = summary["paired"]
    assert sum(paired.values()) == 40
    assert paired["both"] + paired["learnt_only"] == summary["learnt"]["succeeded"]
    out = tmp_path / "eval"
    assert json.loads((out / ev.SUMMARY).read_text()) == json.loads(json.dumps(summary))
    assert (out / ev.PLOT).read_bytes()[:4] == b"\x89PNG"
    assert (out / ev.CONFIG).is_file()


def test_a_torn_results_file_resumes_without_duplicates(tmp_path, checkpoint):
    cfg = config(tmp_path, checkpoint)
    first = ev.evaluate_skill(cfg)
    path = tmp_path / "eval" / ev.RESULTS
    lines = path.read_text().splitlines()
    assert len(lines) == 24
    # A kill mid-write leaves the first 10 lines and half of the 11th.
    path.write_text("\n".join(lines[:10]) + "\n" + lines[10][:7])
    again = ev.evaluate_skill(cfg)
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    keys = [(r["index"], r["policy"]) for r in rows]
    assert len(keys) == len(set(keys)) == 24
    assert again == first


def test_resuming_with_other_settings_is_refused(tmp_path, checkpoint):
    ev.evaluate_skill(config(tmp_path, checkpoint))
    with pytest.raises(ValueError, match="seed"):
        ev.evaluate_skill(config(tmp_path, checkpoint, seed=3))


def test_results_of_other_weights_are_not_resumed(tmp_path, checkpoint):
    ev.evaluate_skill(config(tmp_path, checkpoint))
    tiny_checkpoint(tmp_path / "skill", seed=1)  # other weights, same directory
    with pytest.raises(ValueError, match="other weights"):
        ev.evaluate_skill(config(tmp_path, checkpoint))


def test_no_oracle_runs_the_learnt_skill_only(tmp_path, checkpoint):
    summary = ev.evaluate_skill(config(tmp_path, checkpoint, oracle=False))
    assert "oracle" not in summary and "paired" not in summary
    assert summary["learnt"]["episodes"] == 12


def test_a_missing_checkpoint_is_a_clear_error(tmp_path, capsys):
    code = main(
        [
            "eval-skill",
            "--task",
            "grasp",
            "--checkpoint",
            str(tmp_path / "nope"),
            "--out",
            str(tmp_path / "eval"),
        ]
    )
    assert code == 2
    assert "not a skill checkpoint directory" in capsys.readouterr().err


@pytest.mark.slow
def test_a_real_checkpoint_runs_in_the_oracles_episode(tmp_path):
    """A tiny (untrained-quality) policy drives a real station episode on a test
    object; the oracle runs the same episode and lifts the object."""
    import dataclasses as dc

    import numpy as np
    from w2s_test_networks import TINY_POLICY

    from w2s_drake.learning.bc_training import TrainConfig, train_skill
    from w2s_drake.skills.benchmarks import synthetic_approach_episode

    rng = np.random.default_rng(0)
    records = [
        synthetic_approach_episode(rng, steps=6, points=64, index=i) for i in range(4)
    ]
    train = dc.replace(TrainConfig(network=TINY_POLICY), epochs=1, batch_episodes=2)
    train_skill(train, tmp_path / "skill", records=records, progress=False)
    cfg = ev.SkillEvalConfig(
        task="grasp",
        checkpoint=str(tmp_path / "skill"),
        episodes=1,
        seed=0,
        out=str(tmp_path / "eval"),
    )
    summary = ev.evaluate_skill(cfg)
    rows = ev._read_results(tmp_path / "eval" / ev.RESULTS)
    learnt = next(r for r in rows if r["policy"] == "learnt")
    oracle = next(r for r in rows if r["policy"] == "oracle")
    assert learnt["object_source"] == oracle["object_source"] != ""
    assert learnt["num_steps"] > 0
    assert summary["oracle"]["succeeded"] == 1


def test_the_gripper_offset_is_recorded_and_part_of_the_runs_identity(
    tmp_path, checkpoint
):
    from pydrake.common.yaml import yaml_load_typed

    from w2s_drake.learning.checkpoint import save_gripper_logit_offset

    # None resolves to the checkpoint's own offset, written into config.yaml.
    save_gripper_logit_offset(checkpoint, 0.75)
    ev.evaluate_skill(config(tmp_path, checkpoint))
    path = tmp_path / "eval" / ev.CONFIG
    saved = yaml_load_typed(schema=ev.SkillEvalConfig, filename=str(path))
    assert saved.gripper_logit_offset == 0.75
    # The same offset given explicitly resumes; another one is refused.
    ev.evaluate_skill(config(tmp_path, checkpoint, gripper_logit_offset=0.75))
    with pytest.raises(ValueError, match="gripper_logit_offset"):
        ev.evaluate_skill(config(tmp_path, checkpoint, gripper_logit_offset=0.0))


def test_a_non_finite_gripper_offset_is_a_clear_error(tmp_path, checkpoint, capsys):
    with pytest.raises(ValueError, match="finite"):
        config(tmp_path, checkpoint, gripper_logit_offset=float("inf"))
    args = ["eval-skill", "--task", "grasp", "--checkpoint", checkpoint]
    args += ["--out", str(tmp_path / "e"), "--gripper-logit-offset", "nan"]
    assert main(args) == 2
    assert "finite" in capsys.readouterr().err


def test_approach_bands_are_given_to_the_episodes_and_reported(tmp_path, checkpoint):
    summary = ev.evaluate_skill(
        config(tmp_path, checkpoint, episodes=30, approach_band="all")
    )
    rows = [json.loads(line) for line in (tmp_path / "eval" / ev.RESULTS).open()]
    bands = {r["index"]: r["approach_band"] for r in rows}
    want = ev.approach_bands(
        config(tmp_path, checkpoint, episodes=30, approach_band="all")
    )
    assert bands == dict(enumerate(want))
    for name in ("learnt", "oracle"):
        per_band = summary[name]["per_band"]
        assert list(per_band) == ["top", "oblique", "horizontal"]
        # Equal shares: 10 each, to within one episode.
        assert all(abs(n - 10) <= 1 for _, n in per_band.values())
        assert sum(n for _, n in per_band.values()) == 30
        assert sum(ok for ok, _ in per_band.values()) == summary[name]["succeeded"]
    # One band alone: every episode in it; another band is another evaluation.
    only = ev.evaluate_skill(
        config(
            tmp_path,
            checkpoint,
            episodes=6,
            approach_band="horizontal",
            out=str(tmp_path / "h"),
        )
    )
    assert only["learnt"]["per_band"] == {
        "horizontal": [only["learnt"]["succeeded"], 6]
    }
    with pytest.raises(ValueError, match="approach_band='horizontal'"):
        ev.evaluate_skill(
            config(tmp_path, checkpoint, approach_band="top", out=str(tmp_path / "h"))
        )
    # Without a band nothing is reported per band.
    plain = ev.evaluate_skill(config(tmp_path, checkpoint, out=str(tmp_path / "p")))
    assert "per_band" not in plain["learnt"]


def test_an_unknown_approach_band_is_a_clear_error(tmp_path, checkpoint):
    with pytest.raises(ValueError, match="approach_band 'sideways' is not one of"):
        config(tmp_path, checkpoint, approach_band="sideways")
