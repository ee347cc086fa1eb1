"""Fault injection for demo datasets: a lost manifest refuses (shards untouched) and
can be rebuilt; truncated or corrupt shards are named on load and re-recorded on
resume; a failed first run does not block its corrected rerun; writes are durable."""

import dataclasses as dc
import json
import os
from pathlib import Path

import pytest

from w2s_drake import fileio
from w2s_drake.cli.main import main
from w2s_drake.datasets.demo_dataset import (
    MANIFEST,
    DatasetLayoutError,
    DemoDataset,
    DemoWriter,
    read_manifest,
)
from w2s_drake.datasets.demo_run import DemoRunConfig, run_demos

FN = "w2s_test_episodes:synthetic_episode"


def _config(out: Path, **kw) -> DemoRunConfig:
    kw = {"task": "grasp", "episodes": 20, "shard_size": 3, "episode_fn": FN, **kw}
    return DemoRunConfig(out=str(out), **kw)


def _demos(root: Path) -> dict:
    """{index: the demo's arrays as bytes} (checks the layout on the way)."""
    ds = DemoDataset(root)
    ds.check_layout()
    return {r.spec.index: (r.X_WE.tobytes(), r.target_cloud_E.tobytes()) for r in ds}


def _files(root: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(root.iterdir()) if p.is_file()}


def _cli(out: Path, capsys, *extra) -> tuple[int, list[str]]:
    argv = ["demos", "--task=grasp", "--episodes=20", f"--out={out}"]
    argv += ["--shard-size=3", f"--episode-fn={FN}", "--no-progress", *extra]
    code = main(argv)
    return code, capsys.readouterr().err.strip().splitlines()


@pytest.fixture
def reference(tmp_path) -> dict:
    return _demos(Path(run_demos(_config(tmp_path / "ref"))["out"]))


def test_shards_without_a_manifest_are_refused_untouched_then_rebuilt(
    tmp_path, reference, capsys
):
    out = tmp_path / "run"
    run_demos(_config(out))
    (out / MANIFEST).unlink()
    before = _files(out)
    code, err = _cli(out, capsys)
    assert code == 2 and len(err) == 1
    assert "no manifest.json" in err[0] and "--rebuild-manifest" in err[0]
    assert _files(out) == before  # nothing deleted, nothing written
    with pytest.raises(DatasetLayoutError, match="no manifest.json"):
        DemoDataset(out)
    # Rebuilt from the shards: the failed attempts are run again, same outcomes.
    code, err = _cli(out, capsys, "--rebuild-manifest")
    assert code == 0 and err == []
    assert _demos(out) == reference
    assert read_manifest(out)["counts"] == read_manifest(tmp_path / "ref")["counts"]


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _flip(path: Path) -> None:
    """Same size, different bytes in the middle (a bad disk block)."""
    data = bytearray(path.read_bytes())
    for k in range(len(data) // 2, len(data) // 2 + 64):
        data[k] ^= 0xFF
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("damage", [_truncate, _flip], ids=["truncated", "flipped"])
def test_a_damaged_shard_is_named_and_re_recorded_on_resume(
    tmp_path, reference, capsys, damage
):
    out = tmp_path / "run"
    run_demos(_config(out))
    shard = read_manifest(out)["shards"][1]
    damage(out / shard["file"])
    if damage is _truncate:  # the reader's size check names it at once
        with pytest.raises(DatasetLayoutError) as e:
            DemoDataset(out)
    else:  # a same-size change is found by the checksum
        with pytest.raises(DatasetLayoutError) as e:
            DemoDataset(out).verify()
    message = str(e.value)
    assert shard["file"] in message and str(shard["indices"]) in message
    assert "\n" not in message
    code, err = _cli(out, capsys)
    assert code == 0 and len(err) == 1 and err[0].startswith("w2s demos: warning: ")
    assert shard["file"] in err[0] and str(shard["indices"]) in err[0]
    assert _demos(out) == reference  # nothing lost, nothing duplicated
    DemoDataset(out).verify()
    assert (out / f"{shard['file']}.corrupt").is_file()  # moved aside, not deleted


def test_a_truncated_shard_is_named_when_a_demo_is_loaded(tmp_path):
    out = tmp_path / "run"
    run_demos(_config(out))
    manifest = read_manifest(out)
    shard = manifest["shards"][0]
    _truncate(out / shard["file"])
    del shard["bytes"]  # a manifest from before sizes were recorded
    (out / MANIFEST).write_text(json.dumps(manifest))
    with pytest.raises(DatasetLayoutError, match=shard["file"]) as e:
        DemoDataset(out).load(shard["indices"][0])
    assert str(shard["indices"]) in str(e.value)


def test_a_typo_in_the_episode_fn_writes_nothing_and_blocks_nothing(
    tmp_path, reference, capsys
):
    out = tmp_path / "run"
    code, err = _cli(out, capsys, "--episode-fn=w2s_test_episodes:synthetic_episod")
    assert code == 2 and len(err) == 1 and "has no synthetic_episod" in err[0]
    assert not out.exists()
    code, err = _cli(out, capsys)
    assert code == 0 and _demos(out) == reference


def test_a_run_that_recorded_nothing_does_not_hold_its_directory(tmp_path, reference):
    out = tmp_path / "run"
    # A run of another episode function killed before it recorded anything.
    other = _config(out, episode_fn="w2s_test_episodes:raising_episode")
    DemoWriter(out, task="grasp", shard_size=3, config=dc.asdict(other)).close()
    assert read_manifest(out)["config"]["episode_fn"] == other.episode_fn
    run_demos(_config(out))
    assert _demos(out) == reference


def test_out_pointing_at_a_file_is_one_line(tmp_path, capsys):
    out = tmp_path / "notes.txt"
    out.write_text("mine")
    code, err = _cli(out, capsys)
    assert code == 2 and len(err) == 1 and "is a file" in err[0]
    assert out.read_text() == "mine"


def test_atomic_write_fsyncs_the_file_then_renames_then_fsyncs_the_directory(
    tmp_path, monkeypatch
):
    events = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd):
        events.append(("fsync", Path(os.readlink(f"/proc/self/fd/{fd}")).name))
        real_fsync(fd)

    def replace(a, b):
        events.append(("replace", Path(b).name))
        real_replace(a, b)

    monkeypatch.setattr(fileio.os, "fsync", fsync)
    monkeypatch.setattr(fileio.os, "replace", replace)
    fileio.atomic_write_text(tmp_path / "x.json", "{}")
    assert [e[0] for e in events] == ["fsync", "replace", "fsync"]
    assert events[0][1].startswith(".x.") and events[1][1] == "x.json"
    assert events[2][1] == tmp_path.name
    assert (tmp_path / "x.json").read_text() == "{}"
