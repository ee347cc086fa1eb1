"""Packing a demo dataset: the same demos within the cloud precision, a manifest a
resumed run accepts, smaller files, clear refusals."""

import h5py
import numpy as np
import pytest
from w2s_test_episodes import synthetic_episode

from w2s_drake.datasets import demo_dataset
from w2s_drake.datasets.demo_dataset import (
    CLOUD_DECIMALS,
    DatasetLayoutError,
    DemoDataset,
    DemoWriter,
)
from w2s_drake.datasets.demo_pack import pack_demos
from w2s_drake.datasets.episode import EpisodeSpec


def unpacked_dataset(root, monkeypatch, n=8):
    """A dataset written as before the shards were compressed (no filters)."""
    with monkeypatch.context() as m:
        m.setattr(demo_dataset, "_filters", lambda key, data: {})
        writer = DemoWriter(root, task="grasp", shard_size=3, config={"n": n})
        for i in range(n):
            spec = EpisodeSpec(task="grasp", index=i, seed=50 + i)
            record = synthetic_episode(spec)
            # Clouds the size of a camera's, so that compression shows.
            T = len(record.X_WE)
            rng = np.random.default_rng(i)
            record.target_cloud_E = rng.uniform(-0.2, 0.2, (T, 512, 3)).astype(
                np.float32
            )
            writer.add(record)
        writer.flush(complete=True)
    return root


def test_pack_keeps_the_demos_and_resumes(tmp_path, monkeypatch):
    src = unpacked_dataset(tmp_path / "src", monkeypatch)
    result = pack_demos(src, tmp_path / "dst", progress=False)
    before, after = DemoDataset(src), DemoDataset(tmp_path / "dst")
    assert result["demos"] == len(before) == len(after) > 0
    assert result["bytes_after"] < result["bytes_before"]
    # The clouds (nearly all of a real shard's bytes) take well under half.
    first = after.manifest["shards"][0]
    with (
        h5py.File(src / first["file"]) as a,
        h5py.File(tmp_path / "dst" / first["file"]) as b,
    ):
        key = f"data/demo_{first['indices'][0]}/obs/target_cloud_E"
        assert b[key].id.get_storage_size() < 0.4 * a[key].id.get_storage_size()
    assert after.indices == before.indices
    assert after.manifest["failed"] == before.manifest["failed"]
    for a, b in zip(before, after, strict=True):
        assert a.spec == b.spec and a.scene_yaml == b.scene_yaml
        err = np.abs(a.target_cloud_E - b.target_cloud_E).max()
        assert 0 < err <= 10.0**-CLOUD_DECIMALS + 1e-6
        for field in ("X_WE", "q", "actions", "gripper", "target_raw_count"):
            assert np.array_equal(getattr(a, field), getattr(b, field)), field
    after.verify()
    # A resumed run opens the packed copy without dropping a shard.
    writer = DemoWriter(tmp_path / "dst", task="grasp", shard_size=3, config={})
    assert writer.dropped == []
    assert writer.recorded == set(range(before.counts["attempted"]))
    writer.close()


def test_pack_writes_the_recorded_scenes_home_as_tilde(tmp_path, monkeypatch):
    home = tmp_path / "home"
    monkeypatch.setenv("HOME", str(home))
    mesh = f"{home}/.cache/w2s_drake/meshes/v1_bottle_2_5.obj"
    writer = DemoWriter(tmp_path / "src", task="grasp", shard_size=2, config={})
    for i in range(3):
        record = synthetic_episode(EpisodeSpec(task="grasp", index=i, seed=i))
        record.scene_yaml = f"target:\n  shape: !Mesh {{path: {mesh}}}\n"
        writer.add(record)
    writer.flush(complete=True)
    pack_demos(tmp_path / "src", tmp_path / "dst", progress=False)
    packed = [r.scene_yaml for r in DemoDataset(tmp_path / "dst")]
    assert len(packed) == len(DemoDataset(tmp_path / "src")) > 0
    for text in packed:
        assert str(home) not in text
        assert "path: ~/.cache/w2s_drake/meshes/v1_bottle_2_5.obj" in text


def test_pack_refusals(tmp_path, monkeypatch):
    src = unpacked_dataset(tmp_path / "src", monkeypatch, n=3)
    pack_demos(src, tmp_path / "dst", progress=False)
    with pytest.raises(DatasetLayoutError, match="already holds"):
        pack_demos(src, tmp_path / "dst", progress=False)
    with pytest.raises(ValueError, match="in place"):
        pack_demos(src, src, progress=False)
    with pytest.raises(DatasetLayoutError, match="not a demo dataset"):
        pack_demos(tmp_path / "nothing", tmp_path / "x", progress=False)
