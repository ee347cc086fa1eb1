"""Demonstration datasets: robomimic-like HDF5 shards plus a manifest.

The layout (docs/datasets.md has the full description)::

    DIR/
      run_config.yaml      the DemoRunConfig that made it (demo_run.py)
      manifest.json        completed shards, failed attempts, counts, the config
      shard_00000.hdf5     attrs: format, format_version, task
        data/                attrs: total (steps in the shard), num_demos
          demo_<index>/      attrs: index, seed, task, split, object_source,
                               scene_yaml, success, collision, failure_reason,
                               num_steps, timings (JSON)
            obs/target_cloud_E   (T, N, 3) float32  noisy target cloud in E_t
            obs/target_raw_count (T,)      int32    target pixels seen
            obs/X_WE             (T, 4, 4) float64  end-effector pose
            obs/q                (T, 7)    float64  arm joint angles, rad
            actions              (T, 4, 4) float64  X_EtEt+1
            gripper              (T,)      uint8    gripper label

An episode is *recorded* once the manifest names it: as a demo (in a shard listed in
the manifest) or as a failed attempt. Shards and the manifest are written atomically
(temporary file, then ``os.replace``), the shard first; so a kill at any point leaves
the manifest describing complete shards only. Files the manifest does not name
(temporaries, a shard written just before a kill) are ignored by the reader and
removed by the writer when a run resumes.
"""

from __future__ import annotations

import collections
import fcntl
import json
import os
import re
from collections.abc import Iterator
from pathlib import Path

import h5py
import numpy as np

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.fileio import atomic_write, atomic_write_json

FORMAT = "w2s_drake.demos"
FORMAT_VERSION = 1
MANIFEST = "manifest.json"
LOCK = ".writer.lock"
SHARD_PATTERN = re.compile(r"^shard_(\d{5})\.hdf5$")

# Per-step arrays: HDF5 path inside demo_<index> -> (record field, dtype, shape
# after T; None is any length).
ARRAYS = {
    "obs/target_cloud_E": ("target_cloud_E", np.float32, (None, 3)),
    "obs/target_raw_count": ("target_raw_count", np.int32, ()),
    "obs/X_WE": ("X_WE", np.float64, (4, 4)),
    "obs/q": ("q", np.float64, (7,)),
    "actions": ("actions", np.float64, (4, 4)),
    "gripper": ("gripper", np.uint8, ()),
}
DEMO_ATTRS = (
    "index",
    "seed",
    "task",
    "split",
    "object_source",
    "scene_yaml",
    "success",
    "collision",
    "failure_reason",
    "num_steps",
    "timings",
)


class DatasetLayoutError(ValueError):
    """A dataset directory does not have the documented layout; says what is wrong."""


def shard_name(number: int) -> str:
    return f"shard_{number:05d}.hdf5"


def failure_category(reason: str) -> str:
    """The part of a failure reason before its first ':' ("collision", "dropped")."""
    return reason.split(":", 1)[0].strip() or "unknown"


def read_manifest(out_dir: Path) -> dict | None:
    """The manifest in ``out_dir``, or None if there is none.

    Raises:
        DatasetLayoutError: it exists but is not a demo manifest of this version.
    """
    path = Path(out_dir) / MANIFEST
    if not path.exists():
        return None
    try:
        manifest = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise DatasetLayoutError(f"{path}: not valid JSON ({e})") from e
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise DatasetLayoutError(f"{path}: not a {FORMAT} manifest")
    if manifest.get("format_version") != FORMAT_VERSION:
        raise DatasetLayoutError(
            f"{path}: format_version {manifest.get('format_version')!r}, "
            f"this reader reads {FORMAT_VERSION}"
        )
    for key in ("task", "shards", "failed", "counts", "config"):
        if key not in manifest:
            raise DatasetLayoutError(f"{path}: has no {key!r}")
    return manifest


def count_summary(manifest: dict) -> dict:
    """attempted / succeeded / failed / success_rate / failure_reasons of a manifest."""
    succeeded = sum(len(s["indices"]) for s in manifest["shards"])
    failed = len(manifest["failed"])
    attempted = succeeded + failed
    reasons = collections.Counter(
        failure_category(f["reason"]) for f in manifest["failed"]
    )
    return {
        "attempted": attempted,
        "succeeded": succeeded,
        "failed": failed,
        "success_rate": succeeded / attempted if attempted else 0.0,
        "failure_reasons": dict(sorted(reasons.items())),
    }


def _write_shard(path: Path, task: str, records: list[EpisodeRecord]) -> None:
    """Writes one shard file (not atomically; see DemoWriter.flush)."""
    with h5py.File(path, "w") as f:
        f.attrs["format"] = FORMAT
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["task"] = task
        data = f.create_group("data")
        data.attrs["total"] = sum(r.num_steps for r in records)
        data.attrs["num_demos"] = len(records)
        for r in records:
            demo = data.create_group(f"demo_{r.spec.index}")
            for key, (field, dtype, _) in ARRAYS.items():
                demo.create_dataset(key, data=np.asarray(getattr(r, field), dtype))
            demo.attrs["index"] = r.spec.index
            demo.attrs["seed"] = r.spec.seed
            demo.attrs["task"] = r.spec.task
            demo.attrs["split"] = r.spec.split
            demo.attrs["object_source"] = r.object_source
            demo.attrs["scene_yaml"] = r.scene_yaml
            demo.attrs["success"] = bool(r.success)
            demo.attrs["collision"] = bool(r.collision)
            demo.attrs["failure_reason"] = r.failure_reason
            demo.attrs["num_steps"] = r.num_steps
            demo.attrs["timings"] = json.dumps(r.timings, sort_keys=True)


class DemoWriter:
    """Appends episodes to a dataset directory, in shards of ``shard_size`` demos.

    Successful episodes are buffered and written as a shard once ``shard_size`` have
    gathered; failed ones are recorded in the manifest (rewritten at least every
    ``shard_size`` failures). ``flush()`` writes whatever is buffered; an episode
    that was only buffered when the process died is simply not recorded, so a resumed
    run makes it again.
    """

    def __init__(self, out_dir: Path, *, task: str, shard_size: int, config: dict):
        """Opens ``out_dir`` (creating it) and removes files its manifest does not name.

        Args:
            out_dir: the dataset directory.
            task: "grasp" or "place"; must match an existing manifest's.
            shard_size: demos per shard, >= 1.
            config: the run's configuration, stored in the manifest (JSON-able).

        Raises:
            DatasetLayoutError: an existing manifest is unreadable or of another task.
        """
        if shard_size < 1:
            raise ValueError(f"shard_size must be >= 1, got {shard_size}")
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        # One writer per directory: an exclusive lock the OS drops when this
        # process ends, however it ends (so a kill -9 leaves no stale lock).
        fd = os.open(self.out_dir / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise ValueError(
                f"{self.out_dir}: another run is writing this dataset"
            ) from None
        self._lock = fd
        self.task, self.shard_size = task, shard_size
        try:
            manifest = read_manifest(self.out_dir)
        except DatasetLayoutError:
            self.close()
            raise
        if manifest is None:
            manifest = {
                "format": FORMAT,
                "format_version": FORMAT_VERSION,
                "task": task,
                "complete": False,
                "shards": [],
                "failed": [],
            }
        elif manifest["task"] != task:
            self.close()
            raise DatasetLayoutError(
                f"{self.out_dir}: holds {manifest['task']!r} demos, not {task!r}"
            )
        manifest["config"] = config
        self._manifest = manifest
        self._buffer: list[EpisodeRecord] = []
        self._unsaved_failures = 0
        self._remove_unlisted_files()
        self._save_manifest()

    def close(self) -> None:
        """Releases the directory (buffered demos are not written: flush first)."""
        if getattr(self, "_lock", -1) >= 0:
            os.close(self._lock)
            self._lock = -1

    def __enter__(self) -> DemoWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        self.close()

    @property
    def recorded(self) -> set[int]:
        """Indices of the episodes recorded so far (demos and failed attempts)."""
        done = {i for s in self._manifest["shards"] for i in s["indices"]}
        return done | {f["index"] for f in self._manifest["failed"]}

    @property
    def buffered(self) -> int:
        """Demos waiting for their shard (lost if the process dies now)."""
        return len(self._buffer)

    def counts(self) -> dict:
        """count_summary() of what is recorded (buffered demos not included)."""
        return count_summary(self._manifest)

    def add(self, record: EpisodeRecord) -> None:
        """Records one episode: a demo if it succeeded, a failed attempt otherwise.

        Raises:
            ValueError: the record's arrays are inconsistent (EpisodeRecord.validate).
        """
        if record.success:
            record.validate()
            self._buffer.append(record)
            if len(self._buffer) >= self.shard_size:
                self.flush()
        else:
            reason = record.failure_reason or "unknown"
            self.add_failure(record.spec, reason, collision=record.collision)

    def add_failure(self, spec: EpisodeSpec, reason: str, *, collision: bool = False):
        """Records a failed attempt (an oracle failure or an error running it)."""
        self._manifest["failed"].append(
            {
                "index": spec.index,
                "seed": spec.seed,
                "reason": reason,
                "collision": bool(collision),
            }
        )
        self._unsaved_failures += 1
        if self._unsaved_failures >= self.shard_size:
            self._save_manifest()

    def flush(self, *, complete: bool = False) -> None:
        """Writes buffered demos as a new shard, then the manifest, both atomically.

        Args:
            complete: mark the dataset as finished (every episode of the run recorded).
        """
        if self._buffer:
            name = shard_name(len(self._manifest["shards"]))
            records = sorted(self._buffer, key=lambda r: r.spec.index)
            atomic_write(
                self.out_dir / name, lambda tmp: _write_shard(tmp, self.task, records)
            )
            self._manifest["shards"].append(
                {"file": name, "indices": [r.spec.index for r in records]}
            )
            self._buffer = []
        self._manifest["complete"] = bool(complete)
        self._save_manifest()

    def _save_manifest(self) -> None:
        self._manifest["counts"] = count_summary(self._manifest)
        self._manifest["failed"].sort(key=lambda f: f["index"])
        atomic_write_json(self.out_dir / MANIFEST, self._manifest)
        self._unsaved_failures = 0

    def _remove_unlisted_files(self) -> None:
        """Deletes temporaries and shards the manifest does not list (kill debris)."""
        listed = {s["file"] for s in self._manifest["shards"]}
        for path in self.out_dir.iterdir():
            temporary = path.name.startswith(".") and ".tmp" in path.name
            orphan = SHARD_PATTERN.match(path.name) and path.name not in listed
            if path.is_file() and (temporary or orphan):
                path.unlink()


class DemoDataset:
    """Reads a demo dataset directory (only what its manifest lists).

    ``len(ds)``, ``ds.indices`` (sorted episode indices), ``ds.load(i)`` -> an
    EpisodeRecord, ``for record in ds`` (index order), ``ds.check_layout()``.
    """

    def __init__(self, root: Path):
        """Raises DatasetLayoutError if ``root`` has no readable manifest."""
        self.root = Path(root)
        manifest = read_manifest(self.root)
        if manifest is None:
            raise DatasetLayoutError(f"{self.root}: no {MANIFEST} (not a demo dataset)")
        self.manifest = manifest
        self.task: str = manifest["task"]
        self._shard_of: dict[int, str] = {}
        for shard in manifest["shards"]:
            for index in shard["indices"]:
                if index in self._shard_of:
                    raise DatasetLayoutError(
                        f"{self.root}: demo_{index} is listed in both "
                        f"{self._shard_of[index]} and {shard['file']}"
                    )
                self._shard_of[index] = shard["file"]

    @property
    def indices(self) -> list[int]:
        return sorted(self._shard_of)

    @property
    def counts(self) -> dict:
        return count_summary(self.manifest)

    def __len__(self) -> int:
        return len(self._shard_of)

    def __contains__(self, index: int) -> bool:
        return index in self._shard_of

    def __iter__(self) -> Iterator[EpisodeRecord]:
        for index in self.indices:
            yield self.load(index)

    def load(self, index: int) -> EpisodeRecord:
        """The demo with this episode index.

        Raises:
            KeyError: the dataset has no such demo.
        """
        if index not in self._shard_of:
            raise KeyError(f"{self.root}: no demo_{index}")
        with h5py.File(self.root / self._shard_of[index], "r") as f:
            demo = f[f"data/demo_{index}"]
            a = demo.attrs
            arrays = {field: demo[key][()] for key, (field, _, _) in ARRAYS.items()}
            return EpisodeRecord(
                spec=EpisodeSpec(
                    task=str(a["task"]),
                    index=int(a["index"]),
                    seed=int(a["seed"]),
                    split=str(a["split"]),
                ),
                scene_yaml=str(a["scene_yaml"]),
                object_source=str(a["object_source"]),
                success=bool(a["success"]),
                collision=bool(a["collision"]),
                failure_reason=str(a["failure_reason"]),
                timings=json.loads(a["timings"]),
                **arrays,
            )

    def check_layout(self) -> None:
        """Checks every shard against the documented layout and the manifest.

        Raises:
            DatasetLayoutError: naming the file, demo and key that is wrong.
        """
        m = self.manifest
        where = self.root / MANIFEST
        failed = [f["index"] for f in m["failed"]]
        if len(set(failed)) != len(failed):
            raise DatasetLayoutError(f"{where}: a failed episode is listed twice")
        both = set(failed) & set(self._shard_of)
        if both:
            raise DatasetLayoutError(
                f"{where}: episodes {sorted(both)} are both demos and failures"
            )
        if m["counts"] != count_summary(m):
            raise DatasetLayoutError(
                f"{where}: counts {m['counts']} disagree with the lists "
                f"({count_summary(m)})"
            )
        for shard in m["shards"]:
            self._check_shard(shard["file"], shard["indices"])

    def _check_shard(self, name: str, indices: list[int]) -> None:
        path = self.root / name
        if not SHARD_PATTERN.match(name):
            raise DatasetLayoutError(f"{self.root}: shard name {name!r} is malformed")
        if not path.exists():
            raise DatasetLayoutError(f"{path}: listed in the manifest but missing")
        try:
            f = h5py.File(path, "r")
        except OSError as e:
            raise DatasetLayoutError(f"{path}: not a readable HDF5 file ({e})") from e
        with f:
            for key, want in (
                ("format", FORMAT),
                ("format_version", FORMAT_VERSION),
                ("task", self.task),
            ):
                got = f.attrs.get(key)
                if got != want:
                    raise DatasetLayoutError(
                        f"{path}: attr {key}={got!r}, want {want!r}"
                    )
            if "data" not in f:
                raise DatasetLayoutError(f"{path}: has no 'data' group")
            have = set(f["data"].keys())
            want_demos = {f"demo_{i}" for i in indices}
            if have != want_demos:
                raise DatasetLayoutError(
                    f"{path}: data/ holds {sorted(have - want_demos)} not in the "
                    f"manifest and lacks {sorted(want_demos - have)}"
                )
            for index in indices:
                self._check_demo(path, f["data"][f"demo_{index}"], index)

    def _check_demo(self, path: Path, demo: h5py.Group, index: int) -> None:
        where = f"{path}: data/demo_{index}"
        missing = [a for a in DEMO_ATTRS if a not in demo.attrs]
        if missing:
            raise DatasetLayoutError(f"{where}: missing attrs {missing}")
        if int(demo.attrs["index"]) != index:
            raise DatasetLayoutError(f"{where}: attr index={demo.attrs['index']}")
        if demo.attrs["task"] != self.task or not bool(demo.attrs["success"]):
            raise DatasetLayoutError(f"{where}: not a successful {self.task} episode")
        T = int(demo.attrs["num_steps"])
        for key, (_, dtype, tail) in ARRAYS.items():
            if key not in demo:
                raise DatasetLayoutError(f"{where}: missing {key}")
            d = demo[key]
            shape_ok = len(d.shape) == 1 + len(tail) and all(
                w is None or g == w for g, w in zip(d.shape, (T, *tail), strict=True)
            )
            if d.dtype != dtype or not shape_ok:
                want = ", ".join(str(w if w is not None else "N") for w in (T, *tail))
                raise DatasetLayoutError(
                    f"{where}/{key}: {d.dtype} {d.shape}, want "
                    f"{np.dtype(dtype)} ({want}{',' if not tail else ''})"
                )
