"""evaluate_skill runs each episode as one work item, the oracle then the learnt
skill in the same process: the call order, resuming one half of a pair (also on a
committed evaluation's results), interruptions between the halves, and the episode
specs of committed evaluations (synthetic episodes: bookkeeping only)."""

import json
import shutil
from pathlib import Path

import pytest
from w2s_test_eval import synthetic_eval, tiny_checkpoint

from w2s_drake.datasets.demo_run import episode_seed
from w2s_drake.evaluation import skill_evaluation as ev
from w2s_drake.fileio import load_yaml_typed

FN = "w2s_test_eval:logged_eval"
COMMITTED = Path(__file__).resolve().parents[2] / "data" / "eval"


@pytest.fixture
def calls(tmp_path, monkeypatch):
    """The (index, policy) halves logged_eval ran, in order, read back on call."""
    path = tmp_path / "calls.txt"
    monkeypatch.setenv("W2S_TEST_CALLS", str(path))

    def read() -> list[tuple[int, str]]:
        if not path.is_file():
            return []
        lines = [line.split() for line in path.read_text().splitlines()]
        path.unlink()
        return [(int(i), p) for i, p, _ in lines]

    return read


def config(tmp_path, **kw):
    kw.setdefault("episodes", 5)
    kw.setdefault("out", str(tmp_path / "eval"))
    kw.setdefault("episode_fn", FN)
    checkpoint = tiny_checkpoint(tmp_path / "skill")
    return ev.SkillEvalConfig(task="grasp", checkpoint=checkpoint, **kw)


def clean_summary(cfg):
    return ev.summarise([synthetic_eval(i) for i in ev._items(cfg)], cfg, "")


def keys(cfg):
    rows = ev._read_results(Path(cfg.out) / ev.RESULTS)
    return [(r["index"], r["policy"]) for r in rows if not ev.is_error(r)]


@pytest.mark.parametrize("oracle", [True, False])
def test_each_episode_is_one_item_running_the_oracle_then_the_learnt_skill(
    tmp_path, calls, monkeypatch, oracle
):
    submitted = []
    real = ev.map_unordered

    def spy(fn_path, items, **kw):
        submitted.extend(items)
        return real(fn_path, items, **kw)

    monkeypatch.setattr(ev, "map_unordered", spy)
    cfg = config(tmp_path, oracle=oracle)
    summary = ev.evaluate_skill(cfg)
    assert len(submitted) == 5
    policies = ["oracle", "learnt"] if oracle else ["learnt"]
    want = [(i, p) for i in range(5) for p in policies]
    assert calls() == want
    assert keys(cfg) == want  # the rows of an item are written in its order
    assert ("oracle" in summary) == oracle and summary["learnt"]["episodes"] == 5


def test_a_resume_on_one_half_of_a_pair_runs_only_the_missing_half(tmp_path, calls):
    cfg = config(tmp_path)
    ev.evaluate_skill(cfg)
    calls()
    path = Path(cfg.out) / ev.RESULTS
    rows = ev._read_results(path)
    # Rows as the two-item version wrote them (either half first), less the
    # oracle's half of episode 1 and the learnt half of episode 3.
    rows.sort(key=lambda r: (r["index"], r["policy"]))
    kept = [r for r in rows if (r["index"], r["policy"]) not in DROPPED]
    path.write_text("".join(json.dumps(r) + "\n" for r in kept))
    summary = ev.evaluate_skill(cfg)
    assert calls() == sorted(DROPPED)
    assert sorted(keys(cfg)) == sorted(set(keys(cfg))) and len(keys(cfg)) == 10
    assert summary == ev.evaluate_skill(cfg) and calls() == []
    clean = clean_summary(cfg)
    assert all(summary[n] == clean[n] for n in ("learnt", "oracle", "paired"))


DROPPED = {(1, "oracle"), (3, "learnt")}


@pytest.mark.parametrize("policy", ["oracle", "learnt"])
def test_an_interruption_in_a_half_loses_and_duplicates_nothing(
    tmp_path, calls, monkeypatch, policy
):
    cfg = config(tmp_path)
    monkeypatch.setenv("W2S_TEST_RAISE", f"2:{policy}:interrupt")
    with pytest.raises(KeyboardInterrupt):
        ev.evaluate_skill(cfg)
    # The episodes before are complete; of the interrupted one nothing was written.
    assert keys(cfg) == [(i, p) for i in range(2) for p in ("oracle", "learnt")]
    calls()
    monkeypatch.delenv("W2S_TEST_RAISE")
    summary = ev.evaluate_skill(cfg)
    assert calls() == [(i, p) for i in range(2, 5) for p in ("oracle", "learnt")]
    assert sorted(keys(cfg)) == sorted(set(keys(cfg))) and len(keys(cfg)) == 10
    clean = clean_summary(cfg)
    assert all(summary[n] == clean[n] for n in ("learnt", "oracle", "paired"))


def test_an_error_in_the_oracles_half_still_runs_the_learnt_half(
    tmp_path, calls, monkeypatch
):
    cfg = config(tmp_path)
    monkeypatch.setenv("W2S_TEST_RAISE", "2:oracle:error")
    first = ev.evaluate_skill(cfg)
    assert first["oracle"]["errors"] == 1 and first["oracle"]["episodes"] == 4
    assert first["learnt"] == clean_summary(cfg)["learnt"]
    rows = ev._read_results(Path(cfg.out) / ev.RESULTS)
    (error,) = [r for r in rows if ev.is_error(r)]
    assert (error["index"], error["policy"]) == (2, "oracle")
    assert "RuntimeError: simulator crashed on episode 2" in error["failure_reason"]
    assert set(error) == set(rows[0]) | {"error"}  # the row format of every row
    calls()
    monkeypatch.delenv("W2S_TEST_RAISE")
    again = ev.evaluate_skill(cfg)
    assert calls() == [(2, "oracle")]
    assert again["oracle"] == clean_summary(cfg)["oracle"]


def _committed(name: str) -> Path:
    path = COMMITTED / name
    if not (path / ev.RESULTS).is_file():
        pytest.skip(f"no committed evaluation {name}")
    return path


def test_committed_evaluations_have_the_episodes_of_this_version():
    """Every row of a committed evaluation is of the episode spec this version
    builds for its index (seed, approach band), and its summary is the same."""
    path = _committed("grasp_bands_v2_test_all")
    cfg = load_yaml_typed(ev.SkillEvalConfig, path=path / ev.CONFIG)
    rows = ev._read_results(path / ev.RESULTS)
    specs = {(i.spec.index, i.policy_name): i.spec for i in ev._items(cfg)}
    assert len(rows) == len(specs) == 400
    for r in rows:
        spec = specs[(r["index"], r["policy"])]
        assert (r["seed"], r["approach_band"]) == (spec.seed, spec.approach_band)
        assert r["seed"] == episode_seed(cfg.seed, r["index"])
    digest = (path / ev.WEIGHTS_DIGEST).read_text().strip()
    saved = json.loads((path / ev.SUMMARY).read_text())
    assert ev.summarise(rows, cfg, digest) == saved


def test_a_committed_evaluation_resumes_with_only_its_missing_halves(tmp_path, calls):
    path = _committed("grasp_bands_v2_test_all")
    old = load_yaml_typed(ev.SkillEvalConfig, path=path / ev.CONFIG)
    cfg = config(
        tmp_path,
        episodes=old.episodes,
        approach_band=old.approach_band,
        gripper_logit_offset=old.gripper_logit_offset,
    )
    out = Path(cfg.out)
    out.mkdir()
    shutil.copy(path / ev.RESULTS, out / ev.RESULTS)
    rows = ev._read_results(out / ev.RESULTS)
    missing = {(7, "learnt"), (8, "oracle"), (199, "learnt")}
    kept = [r for r in rows if (r["index"], r["policy"]) not in missing]
    (out / ev.RESULTS).write_text("".join(json.dumps(r) + "\n" for r in kept))
    ev.evaluate_skill(cfg)
    assert sorted(calls()) == sorted(missing)
    after = ev._read_results(out / ev.RESULTS)
    assert after[: len(kept)] == kept  # the old rows untouched, in their order
    assert len(after) == 400 and len(set(keys(cfg))) == 400


@pytest.mark.slow
def test_the_learnt_half_validates_no_grasp_the_oracles_half_validated(
    tmp_path, monkeypatch
):
    """A real grasp episode with fresh verdict files: the oracle's half validates
    the episode's grasps, the learnt skill's half (a tiny untrained policy) reads
    every verdict back."""
    from w2s_drake.oracles import grasp_episode, grasp_validation

    class FreshVerdicts(grasp_validation.GraspValidityCache):
        def __init__(self, cache_root, source, **kw):
            super().__init__(cache_root, source, **kw)
            self.path = tmp_path / "verdicts" / self.path.name
            self._data = (
                json.loads(self.path.read_text()) if self.path.is_file() else {}
            )

    monkeypatch.setattr(grasp_episode, "GraspValidityCache", FreshVerdicts)
    validations = []
    running = []
    real_validate = grasp_validation.validate_grasp_in_station

    def counted(*args, **kw):
        validations.append(running[-1])
        return real_validate(*args, **kw)

    monkeypatch.setattr(grasp_validation, "validate_grasp_in_station", counted)
    monkeypatch.setattr(grasp_episode, "validate_grasp_in_station", counted)
    real_item = ev.run_eval_item

    def run_half(item):
        running.append(item.policy_name)
        return real_item(item)

    monkeypatch.setattr(ev, "run_eval_item", run_half)
    cfg = config(tmp_path, episodes=1, episode_fn=ev.EPISODE_FN)
    ev.evaluate_skill(cfg)
    assert running == ["oracle", "learnt"]
    assert validations and set(validations) == {"oracle"}
    rows = ev._read_results(Path(cfg.out) / ev.RESULTS)
    assert not any(ev.is_error(r) for r in rows)
    assert rows[0]["object_source"] == rows[1]["object_source"] != ""
