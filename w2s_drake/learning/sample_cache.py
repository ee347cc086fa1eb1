"""A disk cache of prepared behaviour-cloning samples, one entry per demo shard.

Preparing a demo's samples (bc_dataset.EpisodeSamples.from_record: FPS and the ball
queries of every step) takes about a second on one core, and training prepares
every demo of its datasets, on every start and every ``--resume``. The cache keeps
the EpisodeSamples of each shard of a demo dataset in one file::

    <root>/<key>.npz     the shard's demos, their steps concatenated

``<root>`` is ``--sample-cache DIR``, else ``$W2S_DRAKE_SAMPLE_CACHE``, else
``$W2S_DRAKE_CACHE/samples``, else ``~/.cache/w2s_drake/samples``. ``key`` is the
SHA-256 of what determines the samples: the shard file's own SHA-256 (its bytes,
not the manifest's record of them), the demo indices the manifest lists in it, the
network fields preparation reads (``num_points`` and the centres, radius and
neighbours of both Set Abstraction layers; not the MLP widths), the versions of
fpsample and torch (the FPS and the ball query) and FORMAT_VERSION (bump it when
preparation changes). Preparation draws no random numbers, so no seed is in the key.
A changed shard, manifest or network config therefore misses; a stale entry is
never read, only left behind (delete ``<root>`` to clear the cache).

Entries are numpy ``.npz`` archives of plain arrays, read with
``allow_pickle=False``; they are written atomically (fileio.atomic_write), so a kill
leaves no partial entry. An entry that cannot be read or does not hold what its key
promises is prepared again with a SampleCacheWarning, and overwritten.

Shards are prepared in ``workers`` processes at once (each shard's samples are a
function of the shard alone, so the result does not depend on the number).
"""

import concurrent.futures
import dataclasses as dc
import hashlib
import json
import multiprocessing
import os
import warnings
import zipfile
from pathlib import Path

import fpsample
import numpy as np
import torch
from tqdm import tqdm

from w2s_drake.datasets.demo_dataset import DemoDataset, file_sha256
from w2s_drake.fileio import atomic_write, one_line
from w2s_drake.learning.bc_dataset import EpisodeSamples
from w2s_drake.learning.pointnet2 import SamplingIndices
from w2s_drake.learning.policy_network import PolicyNetworkConfig

# Bump when EpisodeSamples.from_record (or what it calls) changes its result.
FORMAT_VERSION = 1
ENV_VAR = "W2S_DRAKE_SAMPLE_CACHE"
# Per-step arrays of an entry (EpisodeSamples fields, sampling's by their names).
STEP_ARRAYS = ("points", "empty", "actions", "joint_actions", "gripper")


class SampleCacheWarning(UserWarning):
    """An entry was unreadable (prepared again) or could not be written."""


def default_cache_dir() -> Path:
    """$W2S_DRAKE_SAMPLE_CACHE, else $W2S_DRAKE_CACHE/samples, else
    ~/.cache/w2s_drake/samples."""
    if os.environ.get(ENV_VAR):
        return Path(os.environ[ENV_VAR])
    root = os.environ.get("W2S_DRAKE_CACHE", "")
    return (Path(root) if root else Path.home() / ".cache" / "w2s_drake") / "samples"


def preparation_fields(network: PolicyNetworkConfig) -> dict:
    """The network config fields EpisodeSamples.from_record reads."""
    return {
        "num_points": network.num_points,
        **{
            f"{name}_{field}": getattr(sa, field)
            for name, sa in (("sa1", network.sa1), ("sa2", network.sa2))
            for field in ("centres", "radius_m", "neighbours")
        },
    }


def shard_key(path: Path, indices: list[int], network: PolicyNetworkConfig) -> str:
    """The cache key of the samples of demos ``indices`` of shard file ``path``."""
    what = {
        "format_version": FORMAT_VERSION,
        "shard_sha256": file_sha256(path),
        "indices": sorted(int(i) for i in indices),
        "preparation": preparation_fields(network),
        "fpsample": fpsample.__version__,
        "torch": torch.__version__,
    }
    return hashlib.sha256(json.dumps(what, sort_keys=True).encode()).hexdigest()


def samples_to_arrays(samples: list[EpisodeSamples], key: str) -> dict:
    """The arrays of an entry: each step array concatenated over the episodes, plus
    ``steps`` (per episode), ``object_keys`` and the ``key``."""
    arrays = {
        name: np.concatenate([getattr(s, name) for s in samples])
        for name in STEP_ARRAYS
    }
    for name in SamplingIndices.FIELDS:
        arrays[name] = np.concatenate([getattr(s.sampling, name) for s in samples])
    arrays["steps"] = np.array([s.num_steps for s in samples], np.int64)
    arrays["object_keys"] = np.array([s.object_key for s in samples], dtype=str)
    arrays["key"] = np.array(key)
    return arrays


def samples_from_arrays(arrays: dict, key: str, count: int) -> list[EpisodeSamples]:
    """The ``count`` EpisodeSamples of an entry's arrays.

    Raises:
        ValueError: they are not an entry of ``key`` with ``count`` episodes.
    """
    names = (*STEP_ARRAYS, *SamplingIndices.FIELDS, "steps", "object_keys", "key")
    missing = [n for n in names if n not in arrays]
    if missing:
        raise ValueError(f"lacks {missing}")
    if str(arrays["key"]) != key:
        raise ValueError("holds another key")
    steps = arrays["steps"]
    if len(steps) != count or len(arrays["object_keys"]) != count:
        raise ValueError(f"holds {len(steps)} episodes, the shard {count}")
    total = int(steps.sum())
    if any(len(arrays[n]) != total for n in (*STEP_ARRAYS, *SamplingIndices.FIELDS)):
        raise ValueError("its arrays disagree on the number of steps")
    ends = np.cumsum(steps)
    out = []
    for i, (start, end) in enumerate(zip(ends - steps, ends, strict=True)):
        sl = slice(int(start), int(end))
        out.append(
            EpisodeSamples(
                **{name: arrays[name][sl] for name in STEP_ARRAYS},
                sampling=SamplingIndices(
                    *(arrays[name][sl] for name in SamplingIndices.FIELDS)
                ),
                object_key=str(arrays["object_keys"][i]),
            )
        )
    return out


@dc.dataclass
class SampleCache:
    """The entries under ``root`` (see the module docstring)."""

    root: Path

    def path(self, key: str) -> Path:
        return Path(self.root) / f"{key}.npz"

    def load(self, key: str, count: int) -> list[EpisodeSamples] | None:
        """The entry's samples; None if there is none, or (with a warning) if it is
        unreadable or not what ``key`` promises."""
        path = self.path(key)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as npz:
                arrays = {name: npz[name] for name in npz.files}
            return samples_from_arrays(arrays, key, count)
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
            warnings.warn(
                f"sample cache: {path} is unreadable ({one_line(str(e))}); "
                "preparing its samples again",
                SampleCacheWarning,
                stacklevel=2,
            )
            return None

    def save(self, key: str, samples: list[EpisodeSamples]) -> None:
        """Writes the entry atomically; a failure to write is a warning only."""
        arrays = samples_to_arrays(samples, key)

        def write(tmp: Path) -> None:
            with open(tmp, "wb") as f:
                np.savez(f, **arrays)

        try:
            atomic_write(self.path(key), write)
        except OSError as e:
            warnings.warn(
                f"sample cache: cannot write {self.path(key)} ({one_line(str(e))}); "
                "training goes on without it",
                SampleCacheWarning,
                stacklevel=2,
            )


def prepare_shard(
    dataset: DemoDataset, indices: list[int], network: PolicyNetworkConfig
) -> list[EpisodeSamples]:
    """EpisodeSamples of demos ``indices`` (in that order) of ``dataset``."""
    return [EpisodeSamples.from_record(dataset.load(i), network) for i in indices]


def _worker_init() -> None:
    # One torch thread per worker process: the workers are the parallelism.
    torch.set_num_threads(1)


def dataset_samples(
    dirs: list[str],
    task: str,
    network: PolicyNetworkConfig,
    *,
    cache: SampleCache | None,
    workers: int = 1,
    progress: bool = False,
) -> list[EpisodeSamples]:
    """EpisodeSamples of every demo of the datasets ``dirs``, in directory order
    and, within each, episode index order, from ``cache`` where it holds them;
    shards it lacks are prepared (in ``workers`` processes) and written to it
    (``cache`` None: every shard is prepared, nothing written).

    Raises:
        ValueError: a dataset holds demos of another task, ``workers`` < 1.
        DatasetLayoutError (a ValueError): a directory is not a demo dataset.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    datasets = [DemoDataset(Path(d)) for d in dirs]
    for ds in datasets:
        if ds.task != task:
            raise ValueError(f"{ds.root}: holds {ds.task!r} demos, training {task!r}")
    # Each shard: (dataset position, its sorted indices, its file name).
    shards = [
        (k, sorted(entry["indices"]), entry["file"])
        for k, ds in enumerate(datasets)
        for entry in ds.manifest["shards"]
    ]
    by_index: list[dict[int, EpisodeSamples]] = [{} for _ in datasets]
    bar = tqdm(
        total=sum(len(ds) for ds in datasets),
        desc="sampling",
        unit="demo",
        disable=not progress,
    )
    todo = []
    for k, indices, name in shards:
        key, cached = "", None
        if cache is not None:
            key = shard_key(datasets[k].root / name, indices, network)
            cached = cache.load(key, len(indices))
        if cached is None:
            todo.append((k, indices, key))
            continue
        by_index[k].update(zip(indices, cached, strict=True))
        bar.update(len(indices))

    def done(k: int, indices: list[int], key: str, samples) -> None:
        if cache is not None and samples:
            cache.save(key, samples)
        by_index[k].update(zip(indices, samples, strict=True))
        bar.update(len(indices))

    if workers == 1 or len(todo) <= 1:
        for k, indices, key in todo:
            done(k, indices, key, prepare_shard(datasets[k], indices, network))
    else:
        # spawn: a forked child of a process running torch threads can deadlock.
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(
            min(workers, len(todo)), mp_context=context, initializer=_worker_init
        ) as pool:
            futures = {
                pool.submit(prepare_shard, datasets[k], indices, network): (
                    k,
                    indices,
                    key,
                )
                for k, indices, key in todo
            }
            for future in concurrent.futures.as_completed(futures):
                done(*futures[future], future.result())
    bar.close()
    return [by_index[k][i] for k, ds in enumerate(datasets) for i in ds.indices]
