"""Demo dataset: HDF5 layout, round trip, layout check, debris left by a kill."""

import json

import h5py
import numpy as np
import pytest
from w2s_test_episodes import synthetic_episode

from w2s_drake.datasets.demo_dataset import (
    ARRAYS,
    CLOUD_DECIMALS,
    DatasetLayoutError,
    DemoDataset,
    DemoWriter,
    count_summary,
    file_sha256,
    read_manifest,
)
from w2s_drake.datasets.episode import EpisodeSpec


def specs(n, task="grasp"):
    return [EpisodeSpec(task=task, index=i, seed=1000 + i) for i in range(n)]


def write(tmp_path, n=10, shard_size=3):
    """A finished dataset of n synthetic episodes; returns (dir, records)."""
    writer = DemoWriter(tmp_path, task="grasp", shard_size=shard_size, config={"n": n})
    records = [synthetic_episode(s) for s in specs(n)]
    for r in records:
        writer.add(r)
    writer.flush(complete=True)
    return tmp_path, records


def assert_same_record(a, b):
    assert a.spec == b.spec
    for field in ("scene_yaml", "object_source", "success", "collision", "timings"):
        assert getattr(a, field) == getattr(b, field), field
    assert a.failure_reason == b.failure_reason
    for _, (field, dtype, _) in ARRAYS.items():
        x, y = getattr(a, field), getattr(b, field)
        assert x.dtype == dtype and x.shape == np.shape(y), field
        if field == "target_cloud_E":
            # Stored to CLOUD_DECIMALS decimals: within one unit of the last.
            bound = 10.0**-CLOUD_DECIMALS + 1e-6
            assert np.abs(x - y).max(initial=0.0) <= bound, field
            assert not np.array_equal(x, y) or x.size == 0, "quantised"
        else:
            assert np.array_equal(x, np.asarray(y, dtype)), field


def test_round_trip_and_documented_layout(tmp_path):
    root, records = write(tmp_path)
    wins = [r for r in records if r.success]
    losses = [r for r in records if not r.success]
    assert wins and losses, "the synthetic sample should hold both outcomes"

    ds = DemoDataset(root)
    ds.check_layout()
    assert ds.indices == [r.spec.index for r in wins]
    assert len(ds) == len(wins) and wins[0].spec.index in ds
    for want, got in zip(wins, ds, strict=True):
        assert_same_record(got, want)
    assert ds.counts == {
        "attempted": 10,
        "succeeded": len(wins),
        "failed": len(losses),
        "success_rate": len(wins) / 10,
        "failure_reasons": ds.counts["failure_reasons"],
    }
    assert sum(ds.counts["failure_reasons"].values()) == len(losses)
    with pytest.raises(KeyError, match=f"no demo_{losses[0].spec.index}"):
        ds.load(losses[0].spec.index)

    # The files themselves, read with plain h5py as a user would.
    manifest = json.loads((root / "manifest.json").read_text())
    assert manifest["complete"] and manifest["task"] == "grasp"
    assert [s["file"] for s in manifest["shards"]] == [
        f"shard_{k:05d}.hdf5" for k in range(len(manifest["shards"]))
    ]
    assert all(len(s["indices"]) <= 3 for s in manifest["shards"])
    assert {f["index"] for f in manifest["failed"]} == {r.spec.index for r in losses}
    assert {f["reason"] for f in manifest["failed"]} <= {
        r.failure_reason for r in losses
    }
    first = wins[0]
    with h5py.File(root / "shard_00000.hdf5", "r") as f:
        assert f.attrs["format_version"] == 1 and f.attrs["task"] == "grasp"
        demo = f[f"data/demo_{first.spec.index}"]
        T = first.num_steps
        assert demo["obs/target_cloud_E"].shape == (T, 16, 3)
        assert demo["obs/target_cloud_E"].dtype == np.float32
        assert demo["obs/target_raw_count"].dtype == np.int32
        assert demo["obs/X_WE"].shape == (T, 4, 4)
        assert demo["obs/q"].shape == (T, 7)
        assert demo["actions"].shape == (T, 4, 4)
        assert demo["gripper"].dtype == np.uint8 and demo["gripper"][-1] == 1
        assert demo.attrs["seed"] == first.spec.seed
        assert demo.attrs["num_steps"] == T
        assert json.loads(demo.attrs["timings"]) == first.timings
        assert demo.attrs["scene_yaml"] == first.scene_yaml


def break_key(root, key):
    """A shard written wrong from the start (its manifest entry agrees with it)."""
    path = root / "shard_00000.hdf5"
    with h5py.File(path, "a") as f:
        demo = next(iter(f["data"].values()))
        del demo[key]
        demo.create_dataset(key, data=np.zeros((2, 3), np.float64))
    manifest = read_manifest(root)
    manifest["shards"][0].update(bytes=path.stat().st_size, sha256=file_sha256(path))
    (root / "manifest.json").write_text(json.dumps(manifest))


@pytest.mark.parametrize(
    "damage, message",
    [
        (lambda root: (root / "shard_00001.hdf5").unlink(), "00001.hdf5: missing"),
        (lambda root: break_key(root, "obs/q"), r"obs/q: float64 \(2, 3\), want"),
        (lambda root: break_key(root, "gripper"), "gripper: float64"),
        (lambda root: (root / "shard_00000.hdf5").write_bytes(b"junk"), "truncated"),
    ],
)
def test_layout_check_names_what_is_wrong(tmp_path, damage, message):
    root, _ = write(tmp_path)
    damage(root)
    with pytest.raises(DatasetLayoutError, match=message):
        DemoDataset(root).check_layout()


def test_layout_check_catches_manifest_disagreements(tmp_path):
    root, _ = write(tmp_path)
    manifest = read_manifest(root)
    manifest["counts"]["attempted"] += 1
    (root / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(DatasetLayoutError, match="counts"):
        DemoDataset(root).check_layout()

    manifest = read_manifest(root)
    dropped = manifest["shards"][0]["indices"].pop()
    manifest["counts"] = count_summary(manifest)
    (root / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(DatasetLayoutError, match=f"'demo_{dropped}'.* not in the"):
        DemoDataset(root).check_layout()

    with pytest.raises(DatasetLayoutError, match="no manifest.json"):
        DemoDataset(tmp_path / "nothing_here")


def test_failures_reach_the_manifest_without_a_shard(tmp_path):
    writer = DemoWriter(tmp_path, task="place", shard_size=2, config={})
    for s in specs(2, task="place"):
        writer.add_failure(s, "dropped")
    # Two failures (= shard_size) are saved even though no demo was written.
    manifest = read_manifest(tmp_path)
    assert [f["index"] for f in manifest["failed"]] == [0, 1]
    assert manifest["counts"]["failure_reasons"] == {"dropped": 2}
    assert not list(tmp_path.glob("shard_*"))


def test_reopening_removes_a_kills_debris_and_keeps_what_is_listed(tmp_path):
    root, records = write(tmp_path, n=6)
    before = DemoDataset(root).indices
    # What a kill can leave: a half-written temporary, and a shard written just
    # before the kill whose manifest update never happened.
    (root / ".shard_00009.abc.tmp.hdf5").write_bytes(b"half")
    (root / ".manifest.xyz.tmp.json").write_text("{")
    orphan = root / f"shard_{len(read_manifest(root)['shards']):05d}.hdf5"
    orphan.write_bytes((root / "shard_00000.hdf5").read_bytes())
    assert DemoDataset(root).indices == before  # the reader ignores them
    DemoDataset(root).check_layout()

    with DemoWriter(root, task="grasp", shard_size=3, config={}) as writer:
        assert not orphan.exists() and not list(root.glob(".*tmp*"))
        assert writer.recorded == {r.spec.index for r in records}
        assert DemoDataset(root).indices == before
    with pytest.raises(DatasetLayoutError, match="holds 'grasp' demos, not 'place'"):
        DemoWriter(root, task="place", shard_size=3, config={})


def test_an_inconsistent_success_is_refused(tmp_path):
    writer = DemoWriter(tmp_path, task="grasp", shard_size=3, config={})
    record = next(r for r in map(synthetic_episode, specs(10)) if r.success)
    record.q = record.q[:, :6]
    with pytest.raises(ValueError, match=r"EpisodeRecord.q has shape"):
        writer.add(record)


def test_one_writer_per_directory(tmp_path):
    with DemoWriter(tmp_path, task="grasp", shard_size=2, config={}):
        with pytest.raises(ValueError, match="another run is writing"):
            DemoWriter(tmp_path, task="grasp", shard_size=2, config={})
    # Closed (or its process gone, however it ended): the next run may write.
    DemoWriter(tmp_path, task="grasp", shard_size=2, config={}).close()
