"""The disk cache of prepared behaviour-cloning samples (learning/sample_cache.py):
hits give exactly the prepared samples, a changed shard or preparation config
misses, a bad entry is prepared again with a warning, and it can be turned off.
Every cache here is a temporary directory."""

import dataclasses as dc
import shutil
import warnings

import numpy as np
import pytest
import torch
from safetensors.torch import load_file
from w2s_test_networks import TINY_POLICY

from w2s_drake.cli.main import main
from w2s_drake.datasets.demo_dataset import DemoDataset, DemoWriter
from w2s_drake.learning import checkpoint as ckpt
from w2s_drake.learning import sample_cache as sc
from w2s_drake.learning.bc_dataset import EpisodeSamples, build_samples
from w2s_drake.learning.bc_training import TrainConfig, train_skill
from w2s_drake.learning.pointnet2 import SamplingIndices
from w2s_drake.skills.benchmarks import synthetic_approach_episode

torch.set_num_threads(1)

TINY = TINY_POLICY


def _dataset(root, *, n=5, steps=4, seed=0):
    """A grasp dataset of n synthetic demos in shards of 2 (the last holds 1)."""
    rng = np.random.default_rng(seed)
    with DemoWriter(root, task="grasp", shard_size=2, config={}) as w:
        for i in range(n):
            w.add(synthetic_approach_episode(rng, steps=steps, points=48, index=i))
        w.flush(complete=True)
    return root


def _samples(root, cache, network=TINY, **kw):
    return sc.dataset_samples([str(root)], "grasp", network, cache=cache, **kw)


def _prepared(root, network=TINY):
    """The samples prepared without any cache, from the dataset's records."""
    return build_samples(DemoDataset(root), network)


def _assert_same(a: list[EpisodeSamples], b: list[EpisodeSamples]):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert x.object_key == y.object_key
        for name in sc.STEP_ARRAYS:
            u, v = getattr(x, name), getattr(y, name)
            assert u.dtype == v.dtype and np.array_equal(u, v), name
        for name in SamplingIndices.FIELDS:
            u, v = getattr(x.sampling, name), getattr(y.sampling, name)
            assert u.dtype == v.dtype and np.array_equal(u, v), name


def _no_preparation(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("prepared a sample the cache holds")

    monkeypatch.setattr(EpisodeSamples, "from_record", staticmethod(refuse))


def test_a_hit_gives_exactly_the_prepared_samples(tmp_path, monkeypatch):
    data = _dataset(tmp_path / "demos")
    cache = sc.SampleCache(tmp_path / "cache")
    reference = _prepared(data)
    _assert_same(_samples(data, None), reference)
    assert not (tmp_path / "cache").exists()  # cache None writes nothing
    _assert_same(_samples(data, cache), reference)
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 3  # one per shard
    _no_preparation(monkeypatch)
    _assert_same(_samples(data, cache), reference)


def test_a_changed_shard_misses(tmp_path, monkeypatch):
    data = _dataset(tmp_path / "demos")
    cache = sc.SampleCache(tmp_path / "cache")
    _samples(data, cache)
    # The dataset grown by a shard: only that shard is prepared.
    rng = np.random.default_rng(7)
    with DemoWriter(data, task="grasp", shard_size=2, config={}) as w:
        for i in (5, 6):
            w.add(synthetic_approach_episode(rng, steps=3, points=48, index=i))
        w.flush(complete=True)
    prepared = []
    real = sc.prepare_shard

    def spy(dataset, indices, network):
        prepared.append(indices)
        return real(dataset, indices, network)

    monkeypatch.setattr(sc, "prepare_shard", spy)
    _assert_same(_samples(data, cache), _prepared(data))
    assert prepared == [[5, 6]]
    # The same directory and file names, other demos in them: every shard misses.
    other = _dataset(tmp_path / "other", seed=1)
    for path in other.glob("*"):
        if not path.name.startswith("."):
            shutil.copy(path, data / path.name)
    (data / "shard_00003.hdf5").unlink()
    _assert_same(_samples(data, cache), _prepared(data))
    assert len(prepared) == 4
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 7


def test_a_changed_preparation_config_misses(tmp_path, monkeypatch):
    data = _dataset(tmp_path / "demos", n=2)
    cache = sc.SampleCache(tmp_path / "cache")
    _samples(data, cache)
    for network in (
        dc.replace(TINY, num_points=24),
        dc.replace(TINY, sa1=dc.replace(TINY.sa1, radius_m=0.03)),
        dc.replace(TINY, sa2=dc.replace(TINY.sa2, neighbours=2)),
    ):
        _assert_same(_samples(data, cache, network), _prepared(data, network))
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 4
    # Fields preparation does not read (the MLPs, the head) share the entry.
    _no_preparation(monkeypatch)
    wider = dc.replace(TINY, sa1=dc.replace(TINY.sa1, widths=[4]), action="joint")
    _assert_same(_samples(data, cache, wider), _samples(data, cache))


@pytest.mark.parametrize(
    "damage",
    [
        lambda p: p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2]),
        lambda p: p.write_bytes(b"not an npz"),
        lambda p: np.savez(p, points=np.zeros(3)),
    ],
    ids=["truncated", "garbage", "other arrays"],
)
def test_a_bad_entry_is_prepared_again_with_a_warning(tmp_path, damage):
    data = _dataset(tmp_path / "demos", n=2)
    cache = sc.SampleCache(tmp_path / "cache")
    _samples(data, cache)
    (entry,) = (tmp_path / "cache").glob("*.npz")
    damage(entry)
    with pytest.warns(sc.SampleCacheWarning, match="unreadable"):
        _assert_same(_samples(data, cache), _prepared(data))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _samples(data, cache)  # rewritten: read without a warning


def test_an_entry_of_another_key_is_not_read(tmp_path):
    a, b = _dataset(tmp_path / "a", n=1), _dataset(tmp_path / "b", n=1, seed=1)
    cache = sc.SampleCache(tmp_path / "cache")
    _samples(a, cache)
    (entry,) = (tmp_path / "cache").glob("*.npz")
    key_b = sc.shard_key(b / "shard_00000.hdf5", [0], TINY)
    shutil.copy(entry, cache.path(key_b))
    with pytest.warns(sc.SampleCacheWarning, match="another key"):
        _assert_same(_samples(b, cache), _prepared(b))


def test_an_interrupted_write_leaves_no_entry(tmp_path, monkeypatch):
    data = _dataset(tmp_path / "demos", n=1)
    cache = sc.SampleCache(tmp_path / "cache")

    def die(file, **arrays):
        file.write(b"PK\x03\x04 half an archive")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez", die)
    with pytest.raises(KeyboardInterrupt):
        _samples(data, cache)
    assert not list((tmp_path / "cache").iterdir())


def test_an_unwritable_cache_is_a_warning_only(tmp_path):
    data = _dataset(tmp_path / "demos", n=1)
    (tmp_path / "file").write_text("")
    with pytest.warns(sc.SampleCacheWarning, match="cannot write"):
        got = _samples(data, sc.SampleCache(tmp_path / "file" / "cache"))
    _assert_same(got, _prepared(data))


def _config(data, **kw):
    return TrainConfig(
        network=TINY,
        epochs=1,
        batch_episodes=2,
        chunk_len=3,
        lr=1e-3,
        seed=3,
        data=[str(data)],
        **kw,
    )


def test_training_from_the_cache_is_training_without_it(tmp_path):
    data = _dataset(tmp_path / "demos")
    config = _config(data, val_data=[str(_dataset(tmp_path / "val", n=2, seed=2))])
    cache = str(tmp_path / "cache")
    train_skill(config, tmp_path / "plain", sample_cache=None, progress=False)
    train_skill(config, tmp_path / "miss", sample_cache=cache, progress=False)
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 4  # 3 train, 1 val
    train_skill(config, tmp_path / "hit", sample_cache=cache, progress=False)
    plain = load_file(str(tmp_path / "plain" / ckpt.WEIGHTS))
    for run in ("miss", "hit"):
        weights = load_file(str(tmp_path / run / ckpt.WEIGHTS))
        assert all(torch.equal(plain[k], weights[k]) for k in plain)


def test_the_cli_options_choose_or_disable_the_cache(tmp_path, monkeypatch):
    data = _dataset(tmp_path / "demos", n=2)
    monkeypatch.setenv(sc.ENV_VAR, str(tmp_path / "default"))
    assert sc.default_cache_dir() == tmp_path / "default"
    args = ["train-skill", "--task", "grasp", "--data", str(data), "--epochs", "1"]
    args += ["--batch-episodes", "2", "--no-progress"]
    assert main([*args, "--out", str(tmp_path / "a"), "--no-sample-cache"]) == 0
    assert not (tmp_path / "default").exists()
    chosen = tmp_path / "chosen"
    chosen_args = ["--sample-cache", str(chosen)]
    assert main([*args, "--out", str(tmp_path / "b"), *chosen_args]) == 0
    assert len(list(chosen.glob("*.npz"))) == 1
    assert main([*args, "--out", str(tmp_path / "c")]) == 0
    assert len(list((tmp_path / "default").glob("*.npz"))) == 1
    monkeypatch.delenv(sc.ENV_VAR)
    monkeypatch.setenv("W2S_DRAKE_CACHE", str(tmp_path / "root"))
    assert sc.default_cache_dir() == tmp_path / "root" / "samples"


@pytest.mark.slow
def test_two_workers_prepare_the_same_samples(tmp_path):
    data = _dataset(tmp_path / "demos")
    cache = sc.SampleCache(tmp_path / "cache")
    _assert_same(_samples(data, cache, workers=2), _prepared(data))
    _assert_same(_samples(data, None, workers=2), _prepared(data))
    with pytest.raises(ValueError, match="workers"):
        _samples(data, None, workers=0)
