"""evaluate_skill: rates of the learnt skill and the oracle on the same episodes,
resumable results, summary and plot (synthetic episodes: bookkeeping only)."""

import json

import pytest

from w2s_drake.cli.main import main
from w2s_drake.evaluation import skill_evaluation as ev
from w2s_drake.skills.demo_run import episode_seed

FN = "w2s_test_eval:synthetic_eval"


@pytest.fixture
def checkpoint(tmp_path):
    path = tmp_path / "skill"
    path.mkdir()
    (path / "config.yaml").write_text("task: grasp\n")
    return str(path)


def config(tmp_path, checkpoint, **kw):
    kw.setdefault("episodes", 12)
    return ev.SkillEvalConfig(
        task="grasp",
        checkpoint=checkpoint,
        out=str(tmp_path / "eval"),
        episode_fn=FN,
        **kw,
    )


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
