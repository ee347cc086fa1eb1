"""The method evaluation's summary and plots from a hand-written results.jsonl:
rates per seed, mean and std over seeds, failures by stage; scenes not generated
and errors stay out of the rates; plots are PNG files."""

import json
import math

import pytest

from w2s_drake.cli.main import main
from w2s_drake.evaluation import method_summary as ms


def row(method, env, seed, ep, **kw):
    base = {
        "key": f"{method}/env{env}/seed{seed}/ep{ep}",
        "method": method,
        "env_type": env,
        "seed": seed,
        "episode": ep,
        "success": True,
        "collision": False,
        "stage": "",
        "failure_reason": "",
    }
    return {**base, **kw}


def fail(stage, collision=False):
    return {"success": False, "stage": stage, "collision": collision}


# naive in env 3: seed 0 -> 1/2, seed 1 -> 2/2 (+ a no-scene), seed 2 -> 0/2.
# affordance in env 3: seed 0 -> 2/2 (its first row an error, then rerun);
# env 6: seed 0 -> 0/1 (collision in the skill), seed 1 only an error (no rate).
ROWS = [
    row("naive", 3, 0, 0),
    row("naive", 3, 0, 1, **fail("choose")),
    row("naive", 3, 1, 0),
    row("naive", 3, 1, 1),
    row("naive", 3, 1, 2, **fail("scene")),
    row("naive", 3, 2, 0, **fail("reach")),
    row("naive", 3, 2, 1, **fail("reach", collision=True)),
    row("affordance", 3, 0, 0, error=True, **fail("")),
    row("affordance", 3, 0, 0),
    row("affordance", 3, 0, 1),
    row("affordance", 6, 0, 0, **fail("skill", collision=True)),
    row("affordance", 6, 1, 0, error=True, **fail("")),
    row("naive", 6, 0, 0, **fail("skill")),
    row("naive", 6, 0, 1, **fail("observe")),
]


def test_the_summary_numbers_are_those_of_the_rows():
    s = ms.summarise(ROWS)
    naive3 = s["methods"]["naive"]["env_types"]["3"]
    assert {k: v["success_rate"] for k, v in naive3["per_seed"].items()} == {
        "0": 0.5,
        "1": 1.0,
        "2": 0.0,
    }
    assert naive3["mean"] == pytest.approx(0.5)
    assert naive3["std"] == pytest.approx(0.5)  # sample std of 0.5, 1, 0
    assert naive3["seeds"] == 3 and naive3["episodes"] == 6
    assert naive3["no_scene"] == 1 and naive3["errors"] == 0
    assert naive3["failures"] == {
        "no_start": 1,
        "reach_failed": 1,
        "collision_reach": 1,
        "skill_failed": 0,
        "collision_skill": 0,
    }
    naive6 = s["methods"]["naive"]["env_types"]["6"]
    assert naive6["failures"]["skill_failed"] == 1
    assert naive6["failures"]["no_start"] == 1  # observe: no visible target
    aff3 = s["methods"]["affordance"]["env_types"]["3"]
    # The rerun's outcome replaced the error row.
    assert aff3["per_seed"] == {"0": {"episodes": 2, "successes": 2, "success_rate": 1}}
    assert aff3["errors"] == 0 and aff3["std"] == 0.0
    aff6 = s["methods"]["affordance"]["env_types"]["6"]
    assert list(aff6["per_seed"]) == ["0"] and aff6["errors"] == 1
    assert aff6["mean"] == 0.0 and aff6["failures"]["collision_skill"] == 1
    assert s["methods"]["affordance"]["overall"]["successes"] == 2
    assert (s["episodes"], s["no_scene"], s["errors"]) == (11, 1, 1)
    assert list(s["methods"]) == ["naive", "affordance"]  # the registry's order
    assert s["methods"]["affordance"]["label"] == "ours (perceived geometry)"


def test_an_error_never_replaces_an_outcome():
    rows = [row("naive", 1, 0, 0), row("naive", 1, 0, 0, error=True, **fail(""))]
    cell = ms.summarise(rows)["methods"]["naive"]["env_types"]["1"]
    assert cell["successes"] == 1 and cell["errors"] == 0


def test_a_seed_with_no_counted_episode_has_no_rate():
    rows = [row("naive", 2, 0, 0, **fail("scene"))]
    cell = ms.summarise(rows)["methods"]["naive"]["env_types"]["2"]
    assert cell["mean"] is None and cell["std"] is None and cell["per_seed"] == {}


def test_an_unknown_stage_is_an_error_naming_the_row():
    with pytest.raises(ValueError, match="naive/env1/seed0/ep0: unknown stage 'fly'"):
        ms.summarise([row("naive", 1, 0, 0, **fail("fly"))])


def test_the_plots_are_written_from_the_saved_results(tmp_path):
    s = ms.summarise(ROWS)
    written = ms.plot_figures(s, tmp_path / "plots")
    names = sorted(p.name for p in written)
    # fig3 compares ours with naive; no end-to-end BC or ablation has results.
    assert names == [
        "failures_by_stage.png",
        "fig3_baselines.png",
        "success_by_env_type.png",
    ]
    for path in written:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert path.stat().st_size > 5000


def test_w2s_evaluate_summarise_reads_results_alone(tmp_path, capsys):
    lines = "".join(ms.dumps_row(r) + "\n" for r in ROWS)
    (tmp_path / "results.jsonl").write_text(lines + '{"key": "naive/env1/se')
    assert main(["evaluate", "--summarise", str(tmp_path), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert printed == saved == json.loads(json.dumps(ms.summarise(ROWS)))
    assert (tmp_path / "plots" / "success_by_env_type.png").is_file()


def test_a_damaged_line_before_the_last_is_refused(tmp_path, capsys):
    lines = [ms.dumps_row(r) for r in ROWS[:3]]
    lines[1] = lines[1][:20]
    (tmp_path / "results.jsonl").write_text("\n".join(lines) + "\n")
    assert main(["evaluate", "--summarise", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "line 2 is not a result row" in err


def test_rows_are_strict_json():
    text = ms.dumps_row({"key": "k", "score": math.nan, "x": [math.inf, 1.0]})
    assert json.loads(text) == {"key": "k", "score": None, "x": [None, 1.0]}
