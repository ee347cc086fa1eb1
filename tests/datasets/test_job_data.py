"""scripts/tools/job_data.py: a dataset saved while its job runs, and restored."""

import importlib.util
import subprocess
import sys
from pathlib import Path

from w2s_test_episodes import synthetic_episode, synthetic_scene_rollouts

from w2s_drake.datasets.demo_dataset import DemoDataset, DemoWriter
from w2s_drake.datasets.episode import EpisodeSpec
from w2s_drake.datasets.rollout_dataset import RolloutDataset, RolloutWriter

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "tools" / "job_data.py"
spec = importlib.util.spec_from_file_location("job_data", SCRIPT)
job_data = importlib.util.module_from_spec(spec)
spec.loader.exec_module(job_data)


def job_data_cli(*args):
    """The script run as a user runs it."""
    return subprocess.run(
        [sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True
    )


def add(writer, indices):
    for i in indices:
        writer.add(synthetic_episode(EpisodeSpec(task="grasp", index=i, seed=7 + i)))


def test_save_copies_only_what_the_manifest_lists_then_restores(tmp_path, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    src = tmp_path / "home" / "work" / "demos_a"
    writer = DemoWriter(src, task="grasp", shard_size=2, config={"out": str(src)})
    add(writer, range(6))
    # A job's debris and a shard written but not yet listed stay behind.
    (src / "shard_00099.hdf5").write_bytes(b"not listed")
    saved = tmp_path / "repo" / "data"
    assert job_data.copy_dataset(src, saved / "demos_a") > 0
    names = sorted(p.name for p in (saved / "demos_a").iterdir())
    # The run's --out is written from the home directory, as ~.
    text = (saved / "demos_a" / "manifest.json").read_text()
    assert '"~/work/demos_a"' in text and str(tmp_path) not in text
    assert "shard_00099.hdf5" not in names and ".writer.lock" not in names
    assert len(DemoDataset(saved / "demos_a")) == len(DemoDataset(src))
    # The job goes on; saving again copies the new shards only.
    add(writer, range(6, 10))
    writer.flush(complete=True)
    writer.close()
    before = len(DemoDataset(saved / "demos_a").manifest["shards"])
    copied = job_data.copy_dataset(src, saved / "demos_a")
    after = DemoDataset(saved / "demos_a")
    assert copied == len(after.manifest["shards"]) - before > 0
    after.verify()
    # Restored into a fresh working directory, it resumes as the original.
    out = job_data_cli("restore", saved, "--to", tmp_path / "fresh")
    assert out.returncode == 0, out.stderr
    restored = DemoDataset(tmp_path / "fresh" / "demos_a")
    restored.verify()
    assert restored.indices == DemoDataset(src).indices
    resumed = DemoWriter(
        tmp_path / "fresh" / "demos_a", task="grasp", shard_size=2, config={}
    )
    assert resumed.dropped == [] and resumed.recorded == set(range(10))
    resumed.close()
    # A second restore keeps what is there (a job may be ahead of data/).
    out = job_data_cli("restore", saved, "--to", tmp_path / "fresh")
    assert out.returncode == 0 and "kept" in out.stdout


def test_save_refuses_a_folder_that_is_not_a_dataset(tmp_path):
    out = job_data_cli("save", tmp_path, "--to", tmp_path / "x")
    assert out.returncode == 2 and "not a dataset directory" in out.stderr


def test_a_rollout_dataset_is_saved_and_restored_as_its_manifest_lists(tmp_path):
    src = tmp_path / "work" / "rollouts_a"
    writer = RolloutWriter(src, task="grasp", config={"scenes": 4})
    for i in (0, 1):
        writer.add(synthetic_scene_rollouts(i))
    writer.add_failure(index=2, seed=9, env_type=3, reason="NoStartError: none")
    (src / "scenes" / "scene_999999.npz").write_bytes(b"not listed")
    saved = tmp_path / "repo" / "data"
    assert job_data.copy_dataset(src, saved / "rollouts_a") == 2
    assert sorted(p.name for p in (saved / "rollouts_a" / "scenes").iterdir()) == [
        "scene_000000.npz",
        "scene_000001.npz",
    ]
    writer.add(synthetic_scene_rollouts(3))
    writer.close()
    assert job_data.copy_dataset(src, saved / "rollouts_a") == 1
    out = job_data_cli("restore", saved, "--to", tmp_path / "fresh")
    assert out.returncode == 0, out.stderr
    restored = RolloutDataset(tmp_path / "fresh" / "rollouts_a")
    restored.check_layout()
    assert restored.indices == [0, 1, 3]
    with RolloutWriter(restored.root, task="grasp", config={}) as resumed:
        assert resumed.recorded == {0, 1, 2, 3}
