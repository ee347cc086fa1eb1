"""Rollout datasets: scene files round-trip, a kill's debris is adopted or removed, a
corrupt file is named and rolled out again, one writer at a time."""

import numpy as np
import pytest
from w2s_test_episodes import synthetic_scene_rollouts as record

from w2s_drake.datasets.demo_dataset import DatasetLayoutError
from w2s_drake.datasets.rollout_dataset import (
    MANIFEST,
    RolloutDataset,
    RolloutWriter,
    read_scene,
    scene_file,
    write_scene,
)


def test_a_scene_file_round_trips(tmp_path):
    r = record(3)
    write_scene(tmp_path / "s.npz", r)
    back = read_scene(tmp_path / "s.npz")
    for name in ("q", "success", "collision", "steps", "target_W", "obstacles_W"):
        np.testing.assert_array_equal(getattr(back, name), getattr(r, name))
    assert back.failure_reason == r.failure_reason and back.settings == r.settings
    assert back.obstacles_W.shape == (0, 3)


def test_counts_and_reading(tmp_path):
    with RolloutWriter(tmp_path, task="grasp", config={"a": 1}) as w:
        w.add(record(0))
        w.add(record(1))
        w.add_failure(index=2, seed=7, env_type=3, reason="NoStartError: none")
        w.finish(complete=True)
        assert w.recorded == {0, 1, 2}
    ds = RolloutDataset(tmp_path)
    ds.check_layout()
    assert ds.indices == [0, 1] and ds.manifest["complete"]
    counts = ds.manifest["counts"]
    assert counts["rollouts"] == 8 and counts["simulated"] == 6
    assert counts["successes"] == 2 and counts["failure_reasons"] == {
        "collision": 2,
        "dropped": 2,
    }
    assert counts["by_env_type"]["3"]["failed_scenes"] == 1


def test_debris_of_a_kill_is_adopted_or_removed_and_corruption_named(tmp_path):
    with RolloutWriter(tmp_path, task="grasp", config={}) as w:
        w.add(record(0))
        w.add(record(1))
    # A scene written just before a kill, not yet in the manifest; a temporary.
    write_scene(tmp_path / scene_file(5), record(5))
    (tmp_path / "scenes" / ".scene_000006.npz.tmp123").write_bytes(b"partial")
    # A listed scene truncated on disk.
    path = tmp_path / scene_file(1)
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(DatasetLayoutError, match="scene_000001.npz"):
        RolloutDataset(tmp_path).check_layout()
    with RolloutWriter(tmp_path, task="grasp", config={}) as w:
        assert w.recorded == {0, 5}
        assert any("scene 1 is rolled out again" in r for r in w.repairs)
        assert any("scene 5 adopted" in r for r in w.repairs)
    assert not (tmp_path / "scenes" / ".scene_000006.npz.tmp123").exists()
    assert (tmp_path / scene_file(1)).exists()  # never deleted, only dropped
    RolloutDataset(tmp_path).check_layout()


def test_one_writer_per_directory_and_one_task(tmp_path):
    with RolloutWriter(tmp_path, task="grasp", config={}):
        with pytest.raises(ValueError, match="another run is writing"):
            RolloutWriter(tmp_path, task="grasp", config={})
    with pytest.raises(DatasetLayoutError, match="not 'place'"):
        RolloutWriter(tmp_path, task="place", config={})
    with RolloutWriter(tmp_path, task="grasp", config={}) as w:
        with pytest.raises(ValueError, match="place record"):
            w.add(record(0, task="place"))


def test_unreadable_datasets_are_named(tmp_path):
    with pytest.raises(DatasetLayoutError, match="no manifest.json"):
        RolloutDataset(tmp_path)
    (tmp_path / MANIFEST).write_text("{not json")
    with pytest.raises(DatasetLayoutError, match="not valid JSON"):
        RolloutDataset(tmp_path)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="is a file"):
        RolloutWriter(tmp_path / "file", task="grasp", config={})
