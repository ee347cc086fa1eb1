"""Demo runs: seeds, determinism, errors as failures, resume after interruptions."""

import dataclasses as dc
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from w2s_test_episodes import synthetic_episode

from w2s_drake.cli.main import main
from w2s_drake.datasets.demo_dataset import ARRAYS, DemoDataset, read_manifest
from w2s_drake.datasets.demo_run import (
    DEFAULT_EPISODE_FN,
    DemoRunConfig,
    check_resumable,
    dump_config,
    episode_band,
    episode_seed,
    episode_specs,
    load_config,
    parse_band_mix,
    run_demos,
)
from w2s_drake.executor import ExecutorConfig

HERE = Path(__file__).parent
FN = "w2s_test_episodes:synthetic_episode"


def config(tmp_path, name="run", **kw):
    kw = {"task": "grasp", "episodes": 20, "shard_size": 3, "episode_fn": FN, **kw}
    return DemoRunConfig(out=str(tmp_path / name), **kw)


def contents(root) -> dict:
    """{index: (seed, object_source, per-array bytes)} of a dataset's demos."""
    ds = DemoDataset(root)
    ds.check_layout()
    return {
        r.spec.index: (
            r.spec.seed,
            r.object_source,
            tuple(getattr(r, f).tobytes() for f, _, _ in ARRAYS.values()),
        )
        for r in ds
    }


def expected(cfg) -> tuple[set, set]:
    """Indices that succeed / fail when each spec is run directly."""
    records = [synthetic_episode(s) for s in episode_specs(cfg)]
    return (
        {r.spec.index for r in records if r.success},
        {r.spec.index for r in records if not r.success},
    )


def test_config_validation_and_yaml_round_trip(tmp_path):
    cfg = config(tmp_path, executor=ExecutorConfig(backend="ray", workers=2))
    (tmp_path / "c.yaml").write_text(dump_config(cfg))
    assert load_config(tmp_path / "c.yaml") == cfg
    with pytest.raises(ValueError, match="episodes: must be >= 1, got 0"):
        config(tmp_path, episodes=0)
    with pytest.raises(ValueError, match="task: 'pour'"):
        config(tmp_path, task="pour")
    with pytest.raises(ValueError, match="split: 'dev'"):
        config(tmp_path, split="dev")
    with pytest.raises(ValueError, match="shard_size: must be >= 1"):
        config(tmp_path, shard_size=0)


def test_episode_seeds_are_deterministic_distinct_and_prefix_stable():
    seeds = [episode_seed(7, i) for i in range(500)]
    assert seeds == [episode_seed(7, i) for i in range(500)]
    assert len(set(seeds)) == 500
    assert seeds[:10] != [episode_seed(8, i) for i in range(10)]
    short = episode_specs(DemoRunConfig(episodes=5, seed=7))
    long = episode_specs(DemoRunConfig(episodes=50, seed=7))
    assert long[:5] == short and [s.seed for s in short] == seeds[:5]


def test_run_records_every_episode_once(tmp_path):
    cfg = config(tmp_path)
    summary = run_demos(cfg)
    wins, losses = expected(cfg)
    assert summary["attempted"] == summary["ran"] == 20
    assert summary["succeeded"] == len(wins) and summary["failed"] == len(losses)
    assert summary["success_rate"] == len(wins) / 20
    assert sum(summary["failure_reasons"].values()) == len(losses)
    assert set(contents(cfg.out)) == wins
    manifest = read_manifest(cfg.out)
    assert manifest["complete"] and manifest["config"] == dc.asdict(cfg)
    assert load_config(Path(cfg.out) / "run_config.yaml") == cfg


def test_same_seed_same_dataset_other_seed_other_dataset(tmp_path):
    a = contents(run_demos(config(tmp_path, "a", seed=3))["out"])
    b = contents(run_demos(config(tmp_path, "b", seed=3, shard_size=5))["out"])
    c = contents(run_demos(config(tmp_path, "c", seed=4))["out"])
    assert a == b
    assert a != c


def test_exceptions_become_counted_failures(tmp_path):
    cfg = config(tmp_path, episode_fn="w2s_test_episodes:raising_episode")
    summary = run_demos(cfg)
    failed = {f["index"]: f["reason"] for f in read_manifest(cfg.out)["failed"]}
    for i in range(1, 20, 4):
        assert failed[i] == f"error: RuntimeError: oracle crashed on episode {i}"
    assert summary["failure_reasons"]["error"] == 5
    assert summary["attempted"] == 20
    assert not set(contents(cfg.out)) & set(range(1, 20, 4))


def test_resume_after_ctrl_c_loses_and_duplicates_nothing(tmp_path, monkeypatch):
    reference = contents(run_demos(config(tmp_path, "ref"))["out"])
    cfg = config(tmp_path)
    monkeypatch.setenv("W2S_TEST_STOP_AT", "11")
    with pytest.raises(KeyboardInterrupt):
        run_demos(dc.replace(cfg, episode_fn="w2s_test_episodes:interrupting_episode"))
    # Ctrl-C flushes: episodes 0..10 are recorded, the run is not complete.
    manifest = read_manifest(cfg.out)
    assert manifest["counts"]["attempted"] == 11 and not manifest["complete"]
    # Resuming with another episode function would be a different run.
    with pytest.raises(ValueError, match="holds a different run .*episode_fn"):
        run_demos(cfg)
    monkeypatch.setenv("W2S_TEST_STOP_AT", "-1")
    resumed = dc.replace(cfg, episode_fn="w2s_test_episodes:interrupting_episode")
    summary = run_demos(resumed)
    assert summary["ran"] == 9 and summary["attempted"] == 20
    assert contents(cfg.out) == reference
    # A finished run resumed again has nothing left to do.
    assert run_demos(resumed)["ran"] == 0
    assert contents(cfg.out) == reference and read_manifest(cfg.out)["complete"]


def run_cli(out, fn, episodes=20, env=None, args=()):
    cmd = [
        sys.executable,
        "-m",
        "w2s_drake.cli.main",
        "demos",
        "--task=grasp",
        f"--episodes={episodes}",
        f"--out={out}",
        "--shard-size=3",
        f"--episode-fn=w2s_test_episodes:{fn}",
        "--no-progress",
        "--json",
        *args,
    ]
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(HERE), *sys.path]),
        **(env or {}),
    }
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, text=True)


def test_resume_after_the_process_dies_mid_run(tmp_path):
    reference = contents(run_demos(config(tmp_path, "ref"))["out"])
    out = tmp_path / "run"
    # The process ends abruptly (os._exit, no clean-up) at episode 13.
    proc = run_cli(out, "dying_episode", env={"W2S_TEST_STOP_AT": "13"})
    proc.communicate(timeout=120)
    assert proc.returncode == 9
    recorded = read_manifest(out)["counts"]["attempted"]
    assert 0 < recorded < 13  # buffered demos died with it
    proc = run_cli(out, "dying_episode")
    stdout, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0
    summary = json.loads(stdout.strip().splitlines()[-1])
    assert summary["ran"] == 20 - recorded and summary["attempted"] == 20
    assert contents(out) == reference


def attempted(out) -> int:
    manifest = read_manifest(out)
    return manifest["counts"]["attempted"] if manifest else 0


@pytest.mark.slow
@pytest.mark.parametrize(
    "backend, kills", [("serial", 4), pytest.param("ray", 2, id="ray")]
)
def test_resume_after_kill_9_at_random_moments(tmp_path, backend, kills):
    """SIGKILL a real run several times at random moments; resume until done."""
    if backend == "ray":
        pytest.importorskip("ray")
    reference = contents(run_demos(config(tmp_path, "ref", episodes=40))["out"])
    out = tmp_path / "run"
    args = [f"--backend={backend}", *(["--workers=2"] if backend == "ray" else [])]
    rng = np.random.default_rng(0)
    seen = [0]
    for _ in range(kills):
        env = {"W2S_TEST_SLEEP": "0.1"}
        proc = run_cli(out, "slow_episode", episodes=40, env=env, args=args)
        # Wait for this run to record something new, then kill it a random moment
        # later (while it writes a shard or the manifest, or between episodes).
        while proc.poll() is None and attempted(out) <= seen[-1]:
            time.sleep(0.01)
        time.sleep(float(rng.uniform(0.0, 0.6)))
        proc.send_signal(signal.SIGKILL)
        proc.communicate()
        seen.append(attempted(out))
    print("attempted after each kill:", seen[1:])
    assert any(0 < n < 40 for n in seen[1:]), f"no kill landed mid-run: {seen}"
    # (A local Ray shares the fate of the killed process: nothing is left running.)
    proc = run_cli(out, "slow_episode", episodes=40, args=args)
    stdout, _ = proc.communicate(timeout=300)
    assert proc.returncode == 0
    assert json.loads(stdout.strip().splitlines()[-1])["attempted"] == 40
    assert contents(out) == reference
    assert not list(out.glob(".*tmp*"))


@pytest.mark.slow
def test_ray_backend_writes_the_serial_dataset(tmp_path):
    pytest.importorskip("ray")
    serial = contents(run_demos(config(tmp_path, "serial"))["out"])
    ray_cfg = config(tmp_path, "ray", executor=ExecutorConfig(backend="ray", workers=2))
    summary = run_demos(ray_cfg)
    assert summary["attempted"] == 20
    assert contents(ray_cfg.out) == serial


def test_cli_json_summary_and_bad_input(tmp_path, capsys):
    out = tmp_path / "cli"
    args = ["demos", "--task=place", "--episodes=6", f"--out={out}"]
    assert main([*args, f"--episode-fn={FN}", "--no-progress", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for key in ("attempted", "succeeded", "failed", "success_rate", "wall_s", "busy_s"):
        assert key in summary
    assert summary["attempted"] == 6 and "episodes_per_minute" in summary
    assert isinstance(summary["failure_reasons"], dict)

    def error(argv):
        assert main(argv) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("w2s demos: error: ")
        return lines[0]

    assert "episodes: must be >= 1, got 0" in error(
        ["demos", "--task=grasp", "--episodes=0", f"--out={tmp_path / 'x'}"]
    )
    assert "'pour'" in error(["demos", "--task=pour", "--episodes=3", "--out=x"])
    assert "task 'place' -> 'grasp'" in error(
        ["demos", "--task=grasp", "--episodes=6", f"--out={out}", f"--episode-fn={FN}"]
    )
    assert "would drop it" in error([*args, "--episodes=3", f"--episode-fn={FN}"])
    assert "cannot import" in error(
        [
            "demos",
            "--task=grasp",
            "--episodes=2",
            f"--out={tmp_path / 'y'}",
            "--episode-fn=no_such_module_w2s:f",
        ]
    )


def test_a_run_recorded_before_the_oracles_moved_reads_and_resumes(tmp_path):
    old_fn = "w2s_drake.skills.oracle_rollout:run_oracle_episode"
    cfg = DemoRunConfig(out=str(tmp_path / "old"))
    path = tmp_path / "run_config.yaml"
    path.write_text(dump_config(cfg).replace(DEFAULT_EPISODE_FN, old_fn))
    assert old_fn in path.read_text()
    assert load_config(path).episode_fn == DEFAULT_EPISODE_FN
    manifest = {"config": {**dc.asdict(cfg), "episode_fn": old_fn}}
    manifest.update(shards=[], failed=[{"index": 0, "reason": "dropped"}])
    check_resumable(cfg, manifest)  # the same run: no error
    with pytest.raises(ValueError, match="different run"):
        check_resumable(dc.replace(cfg, episode_fn=FN), manifest)


THIRDS = {"top": 1.0, "oblique": 1.0, "horizontal": 1.0}


def test_a_band_mix_gives_each_band_its_share_in_every_prefix():
    bands = [episode_band(THIRDS, i) for i in range(300)]
    for n in (3, 30, 100, 300):
        counts = [bands[:n].count(b) for b in THIRDS]
        assert all(abs(c - n / 3) < 1 for c in counts), (n, counts)
    # Unequal shares; a band left out never comes; no mix, no band.
    mix = {"top": 1.0, "horizontal": 3.0}
    bands = [episode_band(mix, i) for i in range(200)]
    assert bands.count("horizontal") == 150 and "oblique" not in bands
    assert episode_band({}, 5) == ""


def test_band_mix_config_parsing_and_errors(tmp_path):
    assert parse_band_mix("top=1, horizontal=2.5") == {"top": 1.0, "horizontal": 2.5}
    assert parse_band_mix("") == {}
    with pytest.raises(ValueError, match="'top' is not band=share"):
        parse_band_mix("top")
    with pytest.raises(ValueError, match=r"\['sideways'\] not among top"):
        config(tmp_path, approach_bands={"sideways": 1.0})
    with pytest.raises(ValueError, match="shares must be > 0"):
        config(tmp_path, approach_bands={"top": 0.0})
    cfg = config(tmp_path, approach_bands=THIRDS)
    (tmp_path / "c.yaml").write_text(dump_config(cfg))
    assert load_config(tmp_path / "c.yaml") == cfg


def test_a_banded_run_records_each_episodes_band_and_counts_per_band(tmp_path):
    cfg = config(tmp_path, episodes=12, approach_bands=THIRDS)
    specs = episode_specs(cfg)
    assert [s.approach_band for s in specs] == [
        episode_band(THIRDS, i) for i in range(12)
    ]
    summary = run_demos(cfg)
    per_band = summary["per_band"]
    assert sum(c["attempted"] for c in per_band.values()) == 12
    assert sum(c["succeeded"] for c in per_band.values()) == summary["succeeded"]
    for record in DemoDataset(cfg.out):
        assert record.spec.approach_band == specs[record.spec.index].approach_band
    failed = read_manifest(cfg.out)["failed"]
    assert all(f["approach_band"] == specs[f["index"]].approach_band for f in failed)
    # Another mix is another run; a run from before the bands resumes as one
    # without them.
    with pytest.raises(ValueError, match="approach_bands"):
        run_demos(dc.replace(cfg, approach_bands={"top": 1.0}))
    plain = config(tmp_path, "plain")
    old = {k: v for k, v in dc.asdict(plain).items() if k != "approach_bands"}
    check_resumable(plain, {"config": old, "shards": [], "failed": [{"index": 0}]})
    assert "per_band" not in run_demos(dc.replace(plain, episodes=3))
