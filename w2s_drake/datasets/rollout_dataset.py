"""Affordance rollout datasets: one compressed NPZ file per scene plus a manifest.

The layout (docs/datasets.md has the full description)::

    DIR/
      run_config.yaml      the RolloutRunConfig that made it (affordance/rollout_run.py)
      manifest.json        format, task, scenes recorded, scenes that failed, counts
      scenes/scene_<index>.npz   one scene: its spec, observation and K rollouts

A scene file is self-describing (``meta`` holds its JSON attributes), so the manifest
can always be rebuilt from the files. A scene is *recorded* once the manifest names
it (as rolled out or as failed). Scene files and the manifest are written atomically
(temporary file, fsync, rename), the scene first; a kill at any point leaves a
manifest that lists complete files only. On opening, the writer adopts scene files
the manifest does not list yet (written just before a kill) after checking them,
removes temporaries, and drops listed files that no longer load (their scenes are
rolled out again); nothing else is ever deleted.
"""

from __future__ import annotations

import collections
import dataclasses as dc
import json
import re
import zipfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from w2s_drake.datasets.manifest import (
    MANIFEST,
    DatasetLayoutError,
    DirectoryWriter,
    failure_category,
    lock_directory,
    read_json_manifest,
)
from w2s_drake.fileio import atomic_write, atomic_write_json

FORMAT = "w2s_drake.rollouts"
FORMAT_VERSION = 1
SCENES = "scenes"
SCENE_PATTERN = re.compile(r"^scene_(\d{6})\.npz$")

# Per-rollout arrays (K entries): name -> dtype.
ROLLOUT_ARRAYS = {
    "q": np.float64,
    "success": np.bool_,
    "collision": np.bool_,
    "steps": np.int32,
    "rollout_seed": np.int64,
    "looking_away": np.bool_,
    "distance_m": np.float64,
    "view_angle_rad": np.float64,
    "target_pixels": np.int32,
}
OBSERVATION_ARRAYS = {
    "target_W": np.float32,
    "obstacles_W": np.float32,
    "q_views": np.float64,
}


@dc.dataclass
class SceneRollouts:
    """One scene's record: the scene, its observation and its K rollouts (the
    simulated ones first, then the camera-away negatives)."""

    task: str
    index: int
    seed: int
    env_type: int
    split: str
    scene_yaml: str
    object_source: str
    # The scene observation (world frame, m): (N, 3), (M, 3), and (V, 7) views.
    target_W: np.ndarray
    obstacles_W: np.ndarray
    q_views: np.ndarray
    # Rollouts: start q (K, 7); label (success without collision); collision;
    # skill steps (0: not simulated); noise seed; camera-away flag; the sampler's
    # distance / view angle / target pixels at the start.
    q: np.ndarray
    success: np.ndarray
    collision: np.ndarray
    failure_reason: list[str]
    steps: np.ndarray
    rollout_seed: np.ndarray
    looking_away: np.ndarray
    distance_m: np.ndarray
    view_angle_rad: np.ndarray
    target_pixels: np.ndarray
    # The sampler's tries and rejections, stage timings (s), the work item's
    # settings (JSON-able).
    sampling: dict = dc.field(default_factory=dict)
    timings: dict = dc.field(default_factory=dict)
    settings: dict = dc.field(default_factory=dict)
    # Place: the held object in the hand at every start, as the scene's oracle
    # check held it (oracles.oracle_start.HeldInHand): {"X_EO": 4x4 rows, "width":
    # m, "geometry": the container's ContainerGeometry fields}; its points in its
    # own frame O, (N, 3) m. Empty for grasp.
    held: dict = dc.field(default_factory=dict)
    held_points_O: np.ndarray = dc.field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def num_rollouts(self) -> int:
        return len(self.success)

    def validate(self) -> None:
        """Raises ValueError if the arrays disagree in length or shape."""
        K = self.num_rollouts
        if self.q.shape != (K, 7) or len(self.failure_reason) != K:
            raise ValueError(f"scene {self.index}: q {self.q.shape}, {K} labels")
        for name in ROLLOUT_ARRAYS:
            if len(getattr(self, name)) != K:
                raise ValueError(f"scene {self.index}: {name} has not {K} entries")
        for name in ("target_W", "obstacles_W"):
            a = getattr(self, name)
            if a.ndim != 2 or a.shape[1] != 3:
                raise ValueError(f"scene {self.index}: {name} has shape {a.shape}")

    def meta(self) -> dict:
        return {
            "index": self.index,
            "seed": self.seed,
            "task": self.task,
            "env_type": self.env_type,
            "split": self.split,
            "scene_yaml": self.scene_yaml,
            "object_source": self.object_source,
            "failure_reason": self.failure_reason,
            "sampling": self.sampling,
            "timings": self.timings,
            "settings": self.settings,
            "held": self.held,
        }


def scene_file(index: int) -> str:
    return f"{SCENES}/scene_{index:06d}.npz"


def write_scene(path: Path, record: SceneRollouts) -> None:
    """Writes one scene file (not atomically; RolloutWriter.add does that)."""
    arrays = {n: np.asarray(getattr(record, n), d) for n, d in ROLLOUT_ARRAYS.items()}
    arrays |= {
        n: np.asarray(getattr(record, n), d) for n, d in OBSERVATION_ARRAYS.items()
    }
    arrays["held_points_O"] = np.asarray(record.held_points_O, np.float64)
    arrays["meta"] = np.array(json.dumps(record.meta(), sort_keys=True))
    with open(path, "wb") as f:
        np.savez_compressed(f, **arrays)


def read_scene(path: Path) -> SceneRollouts:
    """Reads and checks one scene file.

    Raises:
        DatasetLayoutError: the file is missing, truncated or not a scene record.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            arrays = {n: data[n] for n in (*ROLLOUT_ARRAYS, *OBSERVATION_ARRAYS)}
            # Files written before place rollouts have no held object.
            if "held_points_O" in data.files:
                arrays["held_points_O"] = data["held_points_O"]
        record = SceneRollouts(**meta, **arrays)
        record.validate()
    except (
        OSError,
        ValueError,
        KeyError,
        TypeError,
        EOFError,
        zipfile.BadZipFile,
    ) as e:
        raise DatasetLayoutError(f"{path}: not a readable scene record ({e})") from None
    return record


def count_summary(manifest: dict) -> dict:
    """Scenes, rollouts, labels per env type and failure reasons of a manifest."""
    by_env: dict[str, collections.Counter] = collections.defaultdict(
        collections.Counter
    )
    reasons: collections.Counter = collections.Counter()
    for s in manifest["scenes"]:
        env = by_env[str(s["env_type"])]
        env["scenes"] += 1
        env["rollouts"] += s["rollouts"]
        env["successes"] += s["successes"]
        env["negatives_away"] += s["away"]
        reasons.update(s["failure_categories"])
    for f in manifest["failed"]:
        by_env[str(f["env_type"])]["failed_scenes"] += 1
    total = collections.Counter()
    for c in by_env.values():
        total.update(c)
    simulated = total["rollouts"] - total["negatives_away"]
    return {
        "scenes": total["scenes"],
        "failed_scenes": len(manifest["failed"]),
        "rollouts": total["rollouts"],
        "simulated": simulated,
        "successes": total["successes"],
        "success_rate": total["successes"] / simulated if simulated else 0.0,
        "by_env_type": {k: dict(sorted(v.items())) for k, v in sorted(by_env.items())},
        "failure_reasons": dict(sorted(reasons.items())),
    }


def _entry(record: SceneRollouts) -> dict:
    simulated = ~np.asarray(record.looking_away, bool)
    categories = collections.Counter(
        failure_category(r)
        for r, ok, sim in zip(
            record.failure_reason, record.success, simulated, strict=True
        )
        if sim and not ok
    )
    return {
        "index": record.index,
        "seed": record.seed,
        "env_type": record.env_type,
        "file": scene_file(record.index),
        "rollouts": record.num_rollouts,
        "successes": int(np.sum(record.success)),
        "away": int(np.sum(record.looking_away)),
        "failure_categories": dict(sorted(categories.items())),
    }


def read_manifest(root: Path) -> dict | None:
    """The manifest in ``root``, or None if there is none.

    Raises:
        DatasetLayoutError: it exists but is not a rollout manifest of this version.
    """
    return read_json_manifest(
        root,
        format=FORMAT,
        version=FORMAT_VERSION,
        keys=("task", "scenes", "failed", "config"),
    )


class RolloutWriter(DirectoryWriter):
    """Records scenes into a rollout dataset directory, one file per scene; see the
    module docstring for what opening it checks and repairs."""

    def __init__(self, root: Path, *, task: str, config: dict):
        self.root = Path(root)
        if self.root.exists() and not self.root.is_dir():
            raise ValueError(f"{self.root} is a file, not a dataset directory")
        (self.root / SCENES).mkdir(parents=True, exist_ok=True)
        self._lock = lock_directory(self.root)
        try:
            manifest = read_manifest(self.root)
        except DatasetLayoutError:
            self.close()
            raise
        if manifest is None:
            manifest = {
                "format": FORMAT,
                "format_version": FORMAT_VERSION,
                "task": task,
                "complete": False,
                "scenes": [],
                "failed": [],
            }
        elif manifest["task"] != task:
            self.close()
            raise DatasetLayoutError(
                f"{self.root}: holds {manifest['task']!r} rollouts, not {task!r}"
            )
        manifest["config"] = config
        self._manifest = manifest
        self.repairs = self._check_files()
        self._save()

    @property
    def recorded(self) -> set[int]:
        """Scene indices recorded so far (rolled out or failed)."""
        done = {s["index"] for s in self._manifest["scenes"]}
        return done | {f["index"] for f in self._manifest["failed"]}

    def counts(self) -> dict:
        return count_summary(self._manifest)

    def add(self, record: SceneRollouts) -> None:
        """Writes a scene's file, then the manifest naming it (both atomically)."""
        if record.task != self._manifest["task"]:
            raise ValueError(f"scene {record.index} is a {record.task} record")
        record.validate()
        atomic_write(
            self.root / scene_file(record.index), lambda tmp: write_scene(tmp, record)
        )
        self._manifest["scenes"].append(_entry(record))
        self._save()

    def add_failure(self, *, index: int, seed: int, env_type: int, reason: str):
        """Records a scene that gave no rollouts (no validated scene, no start...)."""
        self._manifest["failed"].append(
            {"index": index, "seed": seed, "env_type": env_type, "reason": reason}
        )
        self._save()

    def finish(self, *, complete: bool) -> None:
        self._manifest["complete"] = bool(complete)
        self._save()

    def _save(self) -> None:
        self._manifest["scenes"].sort(key=lambda s: s["index"])
        self._manifest["failed"].sort(key=lambda f: f["index"])
        self._manifest["counts"] = count_summary(self._manifest)
        atomic_write_json(self.root / MANIFEST, self._manifest)

    def _check_files(self) -> list[str]:
        """Adopts complete unlisted scene files, drops listed ones that do not load,
        removes temporaries; says what it did."""
        said = []
        listed = {s["file"]: s for s in self._manifest["scenes"]}
        keep = []
        for entry in self._manifest["scenes"]:
            try:
                read_scene(self.root / entry["file"])
                keep.append(entry)
            except DatasetLayoutError as e:
                said.append(f"scene {entry['index']} is rolled out again: {e}")
        self._manifest["scenes"] = keep
        failed = {f["index"] for f in self._manifest["failed"]}
        for path in sorted((self.root / SCENES).iterdir()):
            name = f"{SCENES}/{path.name}"
            if path.name.startswith(".") and ".tmp" in path.name:
                path.unlink()
            elif SCENE_PATTERN.match(path.name) and name not in listed:
                try:
                    record = read_scene(path)
                except DatasetLayoutError as e:
                    said.append(f"{name} left alone, unreadable: {e}")
                    continue
                if record.index not in failed:
                    self._manifest["scenes"].append(_entry(record))
                    said.append(f"scene {record.index} adopted from {name}")
        return said


class RolloutDataset:
    """Reads a rollout dataset (only what its manifest lists).

    ``len(ds)`` scenes, ``ds.indices``, ``ds.load(i)`` -> SceneRollouts,
    ``for record in ds`` (index order), ``ds.check_layout()``.
    """

    def __init__(self, root: Path):
        self.root = Path(root)
        manifest = read_manifest(self.root)
        if manifest is None:
            raise DatasetLayoutError(
                f"{self.root}: no {MANIFEST} (not a rollout dataset, or its run never "
                "started)"
            )
        self.manifest = manifest
        self.task: str = manifest["task"]
        self._file = {s["index"]: s["file"] for s in manifest["scenes"]}

    @property
    def indices(self) -> list[int]:
        return sorted(self._file)

    def __len__(self) -> int:
        return len(self._file)

    def load(self, index: int) -> SceneRollouts:
        if index not in self._file:
            raise KeyError(f"{self.root} records no scene {index}")
        return read_scene(self.root / self._file[index])

    def __iter__(self) -> Iterator[SceneRollouts]:
        for index in self.indices:
            yield self.load(index)

    def check_layout(self) -> None:
        """Loads every listed scene; raises DatasetLayoutError naming the first bad
        file (a resumed run rolls its scene out again)."""
        for index in self.indices:
            record = self.load(index)
            if record.index != index or record.task != self.task:
                raise DatasetLayoutError(
                    f"{self._file[index]} holds scene {record.index} ({record.task}), "
                    f"the manifest says {index} ({self.task})"
                )
