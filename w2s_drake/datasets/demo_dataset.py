"""Demonstration datasets: robomimic-like HDF5 shards plus a manifest.

The layout (docs/datasets.md has the full description)::

    DIR/
      run_config.yaml      the DemoRunConfig that made it (demo_run.py)
      manifest.json        completed shards, failed attempts, counts, the config
      shard_00000.hdf5     attrs: format, format_version, task
        data/                attrs: total (steps in the shard), num_demos
          demo_<index>/      attrs: index, seed, task, split, approach_band,
                               object_source, scene_yaml, success, collision,
                               failure_reason, num_steps, timings (JSON)
            obs/target_cloud_E   (T, N, 3) float32  noisy target cloud in E_t
            obs/target_raw_count (T,)      int32    target pixels seen
            obs/X_WE             (T, 4, 4) float64  end-effector pose
            obs/q                (T, 7)    float64  arm joint angles, rad
            actions              (T, 4, 4) float64  X_EtEt+1
            gripper              (T,)      uint8    gripper label

An episode is *recorded* once the manifest names it: as a demo (in a shard listed in
the manifest) or as a failed attempt. Shards and the manifest are written atomically
(temporary file, fsync, ``os.replace``, fsync of the directory), the shard first; so a
kill at any point leaves the manifest describing complete shards only. The manifest
stores each shard's size and SHA-256. Files the manifest does not name are ignored by
the reader; the writer, when a run resumes, removes temporaries and the one shard a
kill can leave unlisted (the next shard number), and keeps anything else.

Nothing is trusted blindly: the reader checks each listed shard's size and opens it;
the writer, on resume, also checks its SHA-256 and the demos it holds, moves a bad
shard aside (``shard_N.hdf5.corrupt``), says so, and the run records its episodes
again. A directory with shards but no manifest is refused, never cleared
(``demo_run.rebuild_manifest`` makes a manifest from the shards).
"""

from __future__ import annotations

import collections
import hashlib
import json
import os
import re
from collections.abc import Iterator
from pathlib import Path

import h5py
import numpy as np

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.datasets.manifest import (
    MANIFEST,
    DatasetLayoutError,
    DirectoryWriter,
    failure_category,
    lock_directory,
    read_json_manifest,
)
from w2s_drake.fileio import atomic_write, atomic_write_json, one_line

FORMAT = "w2s_drake.demos"
FORMAT_VERSION = 1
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


def shard_name(number: int) -> str:
    return f"shard_{number:05d}.hdf5"


def shard_number(name: str) -> int | None:
    """The number of a shard file name, None if it is not one."""
    match = SHARD_PATTERN.match(name)
    return int(match.group(1)) if match else None


def file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def shard_problem(root: Path, entry: dict, *, task: str, deep: bool) -> str:
    """Why the listed shard ``entry`` cannot be trusted, or "" if it can.

    Checks that it exists, has the size the manifest recorded and opens as HDF5
    holding exactly the listed demos; ``deep`` also checks its SHA-256 and reads
    every array (older manifests recorded no size or checksum: those checks are
    skipped for them).
    """
    path = Path(root) / entry["file"]
    if not path.is_file():
        return "missing"
    size = path.stat().st_size
    if "bytes" in entry and size != entry["bytes"]:
        return (
            f"truncated or overwritten ({size} bytes, the manifest says "
            f"{entry['bytes']})"
        )
    if deep and "sha256" in entry and file_sha256(path) != entry["sha256"]:
        return "corrupt (its SHA-256 differs from the manifest's)"
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("task") != task or "data" not in f:
                return f"not a {task} demo shard"
            have = set(f["data"].keys())
            want = {f"demo_{i}" for i in entry["indices"]}
            if not want <= have:
                return f"lacks {sorted(want - have)}"
            if deep:
                for name in want:
                    for key in ARRAYS:
                        f["data"][name][key][()]
    except (OSError, KeyError, RuntimeError) as e:
        return f"unreadable ({one_line(e)})"
    return ""


def read_manifest(out_dir: Path) -> dict | None:
    """The manifest in ``out_dir``, or None if there is none.

    Raises:
        DatasetLayoutError: it exists but is not a demo manifest of this version.
    """
    return read_json_manifest(
        out_dir,
        format=FORMAT,
        version=FORMAT_VERSION,
        keys=("task", "shards", "failed", "counts", "config"),
    )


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


# Clouds are stored to CLOUD_DECIMALS decimals of a metre (HDF5's scale-offset
# filter; read back as float32 like any other array): an error of at most 1 mm,
# unbiased, standard deviation 0.3 mm on the banded grasp demos, against the 2 mm
# extrinsic noise (perception.noise) the clouds already carry (together 2.02 mm),
# for a quarter of the bytes with gzip. Everything else is stored losslessly
# (gzip). Readers see the layout above either way.
CLOUD_DECIMALS = 3


def _filters(key: str, data: np.ndarray) -> dict:
    """h5py create_dataset keywords for one array (empty arrays are stored plain:
    HDF5 filters need a chunked, non-empty dataset)."""
    if data.size == 0:
        return {}
    if key == "obs/target_cloud_E":
        return {"scaleoffset": CLOUD_DECIMALS, "compression": "gzip"}
    return {"compression": "gzip", "shuffle": True}


def write_shard(path: Path, task: str, records: list[EpisodeRecord]) -> None:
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
                data_ = np.asarray(getattr(r, field), dtype)
                demo.create_dataset(key, data=data_, **_filters(key, data_))
            demo.attrs["index"] = r.spec.index
            demo.attrs["seed"] = r.spec.seed
            demo.attrs["task"] = r.spec.task
            demo.attrs["split"] = r.spec.split
            demo.attrs["approach_band"] = r.spec.approach_band
            demo.attrs["source"] = r.spec.source
            demo.attrs["object_source"] = r.object_source
            demo.attrs["scene_yaml"] = r.scene_yaml
            demo.attrs["success"] = bool(r.success)
            demo.attrs["collision"] = bool(r.collision)
            demo.attrs["failure_reason"] = r.failure_reason
            demo.attrs["num_steps"] = r.num_steps
            demo.attrs["timings"] = json.dumps(r.timings, sort_keys=True)


def new_manifest(task: str) -> dict:
    """The manifest of an empty dataset (no shards, no failed attempts)."""
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "task": task,
        "complete": False,
        "shards": [],
        "failed": [],
    }


class DemoWriter(DirectoryWriter):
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
        self._lock = lock_directory(self.out_dir)
        self.task, self.shard_size = task, shard_size
        try:
            manifest = read_manifest(self.out_dir)
        except DatasetLayoutError:
            self.close()
            raise
        if manifest is None:
            shards = sorted(p.name for p in self.out_dir.glob("shard_*.hdf5"))
            if shards:
                self.close()
                raise DatasetLayoutError(
                    f"{self.out_dir}: holds {len(shards)} shard files but no "
                    f"{MANIFEST}; nothing was changed. Rebuild the manifest from the "
                    "shards (w2s demos with the same settings and --rebuild-manifest), "
                    "or move the shards away to start afresh"
                )
            manifest = new_manifest(task)
        elif manifest["task"] != task:
            self.close()
            raise DatasetLayoutError(
                f"{self.out_dir}: holds {manifest['task']!r} demos, not {task!r}"
            )
        manifest["config"] = config
        self._manifest = manifest
        self._buffer: list[EpisodeRecord] = []
        self._unsaved_failures = 0
        # Shards that failed their check on opening: (file, indices, why, moved to).
        self.dropped: list[dict] = self._drop_bad_shards()
        self._remove_unlisted_files()
        self._save_manifest()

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
                "approach_band": spec.approach_band,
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
            name = shard_name(self._next_shard_number())
            records = sorted(self._buffer, key=lambda r: r.spec.index)
            path = self.out_dir / name
            atomic_write(path, lambda tmp: write_shard(tmp, self.task, records))
            self._manifest["shards"].append(
                {
                    "file": name,
                    "indices": [r.spec.index for r in records],
                    "bytes": path.stat().st_size,
                    "sha256": file_sha256(path),
                }
            )
            self._buffer = []
        self._manifest["complete"] = bool(complete)
        self._save_manifest()

    def _save_manifest(self) -> None:
        self._manifest["counts"] = count_summary(self._manifest)
        self._manifest["failed"].sort(key=lambda f: f["index"])
        atomic_write_json(self.out_dir / MANIFEST, self._manifest)
        self._unsaved_failures = 0

    def _next_shard_number(self) -> int:
        """One past every listed shard and every shard file present."""
        numbers = [shard_number(s["file"]) for s in self._manifest["shards"]]
        numbers += [shard_number(p.name) for p in self.out_dir.glob("shard_*.hdf5")]
        return 1 + max((n for n in numbers if n is not None), default=-1)

    def _drop_bad_shards(self) -> list[dict]:
        """Moves listed shards that fail a deep check aside and unlists them, so
        their episodes count as not recorded and a resumed run makes them again."""
        dropped, kept = [], []
        for entry in self._manifest["shards"]:
            why = shard_problem(self.out_dir, entry, task=self.task, deep=True)
            if not why:
                kept.append(entry)
                continue
            path, moved = self.out_dir / entry["file"], ""
            if path.exists():
                target = path.with_name(path.name + ".corrupt")
                k = 1
                while target.exists():
                    target, k = path.with_name(f"{path.name}.corrupt{k}"), k + 1
                os.replace(path, target)
                moved = target.name
            dropped.append(
                {
                    "file": entry["file"],
                    "indices": list(entry["indices"]),
                    "problem": why,
                    "moved_to": moved,
                }
            )
        self._manifest["shards"] = kept
        return dropped

    def _remove_unlisted_files(self) -> None:
        """Deletes what a kill leaves: temporaries, and the shard written just before
        the manifest that would have listed it (numbered after every listed one).
        Any other unlisted file is kept (the reader ignores it)."""
        numbers = [shard_number(s["file"]) for s in self._manifest["shards"]]
        after = 1 + max(numbers, default=-1)
        for path in self.out_dir.iterdir():
            temporary = path.name.startswith(".") and ".tmp" in path.name
            number = shard_number(path.name)
            orphan = number is not None and number >= after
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
        for shard in manifest["shards"]:
            why = shard_problem(self.root, shard, task=self.task, deep=False)
            if why:
                raise DatasetLayoutError(_bad_shard(self.root, shard, why))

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
        name = self._shard_of[index]
        try:
            return self._load(name, index)
        except (OSError, KeyError, RuntimeError, ValueError) as e:
            entry = next(s for s in self.manifest["shards"] if s["file"] == name)
            why = f"demo_{index} is unreadable ({one_line(e)})"
            raise DatasetLayoutError(_bad_shard(self.root, entry, why)) from None

    def _load(self, name: str, index: int) -> EpisodeRecord:
        with h5py.File(self.root / name, "r") as f:
            demo = f[f"data/demo_{index}"]
            a = demo.attrs
            arrays = {field: demo[key][()] for key, (field, _, _) in ARRAYS.items()}
            return EpisodeRecord(
                spec=EpisodeSpec(
                    task=str(a["task"]),
                    index=int(a["index"]),
                    seed=int(a["seed"]),
                    split=str(a["split"]),
                    approach_band=str(a.get("approach_band", "")),
                    source=str(a.get("source", "")),
                ),
                scene_yaml=str(a["scene_yaml"]),
                object_source=str(a["object_source"]),
                success=bool(a["success"]),
                collision=bool(a["collision"]),
                failure_reason=str(a["failure_reason"]),
                timings=json.loads(a["timings"]),
                **arrays,
            )

    def verify(self) -> None:
        """Checks every listed shard's SHA-256 and reads every array (slow: reads
        the whole dataset); raises DatasetLayoutError naming the shard."""
        for shard in self.manifest["shards"]:
            why = shard_problem(self.root, shard, task=self.task, deep=True)
            if why:
                raise DatasetLayoutError(_bad_shard(self.root, shard, why))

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


def _bad_shard(root: Path, entry: dict, why: str) -> str:
    indices = entry["indices"]
    return (
        f"{Path(root) / entry['file']}: {why}; it held episodes {indices}. Rerun "
        "w2s demos with the same settings to record them again"
    )
