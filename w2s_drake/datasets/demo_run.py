"""A demonstration run: N oracle episodes, in parallel, into a resumable dataset.

A run *attempts* ``episodes`` episodes with indices 0..N-1; the successful ones become
demos, the rest are counted as failed attempts with their reasons. (It does not keep
going until N demos: the success rate over a fixed, seeded sample of episodes is a
figure we report, and a fixed sample keeps runs comparable and resumable.)

Episode ``i`` gets the seed ``episode_seed(run_seed, i)``, so the episode sample depends
on the run seed only, not on the backend, the worker count or the order episodes
finish in; and a run with more episodes extends one with fewer.

With ``approach_bands`` (a band mix, e.g. ``{top: 1, oblique: 1, horizontal: 1}``),
episode i is given the band ``episode_band(mix, i)`` in its EpisodeSpec: the bands
take the mix's shares of the run, interleaved so that every prefix of the run holds
each band's share to within one episode; a grasp episode then chooses its grasp in
that band, a place episode its start (and so its carry and release orientation)
(oracles/approach_bands.py, place_episode.py). Empty: the open
episodes' own choice, as every run before the bands.

With ``rollouts`` (a BC2 run, baselines/bc2_demos.py), episode i instead
demonstrates reaching the i-th successful start of that rollout dataset (scenes in
index order, then their rollouts; the first ``rollout_scenes`` scenes, or all of a
finished dataset), named in its EpisodeSpec's ``source``. With ``env_types`` (an
end-to-end run, baselines/e2e_demos.py), episode i generates an oracle-validated
scene of env type ``env_types[i % len(env_types)]`` from its seed (the type named
in its ``source``: scene_source) and demonstrates the whole episode there.

Running the same config into the same directory again resumes it: episodes the
manifest records (as demos or as failed attempts) are not run again; those of a shard
that fails its check on resume (demo_dataset.py) are. A run that recorded nothing
(say, its episode function did not import) does not hold its directory: a corrected
rerun starts afresh there.
"""

import dataclasses as dc
import time
from pathlib import Path

import h5py
import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from w2s_drake.datasets.demo_dataset import (
    MANIFEST,
    DatasetLayoutError,
    DemoWriter,
    count_summary,
    file_sha256,
    new_manifest,
    read_manifest,
    shard_number,
)
from w2s_drake.datasets.episode import (
    APPROACH_BANDS,
    TASKS,
    EpisodeRecord,
    EpisodeSpec,
)
from w2s_drake.executor import ExecutorConfig, map_unordered, resolve
from w2s_drake.fileio import (
    atomic_write_json,
    atomic_write_text,
    load_yaml_typed,
    output_directory,
)
from w2s_drake.scenes.spec import ENV_TYPES

DEFAULT_EPISODE_FN = "w2s_drake.oracles.oracle_episode:run_oracle_episode"
# Episode functions recorded under a module path that has since moved (the layout of
# docs/architecture.md), read as their new path so old runs still resume.
MOVED_EPISODE_FNS = {
    "w2s_drake.skills.oracle_rollout:run_oracle_episode": DEFAULT_EPISODE_FN,
}
BC2_EPISODE_FN = "w2s_drake.baselines.bc2_demos:run_bc2_demo_episode"
E2E_EPISODE_FN = "w2s_drake.baselines.e2e_demos:run_e2e_demo_episode"
RUN_CONFIG = "run_config.yaml"
# Fields that must agree for a directory to be resumed (the rest say how to run).
IDENTITY = (
    "task",
    "seed",
    "split",
    "episode_fn",
    "approach_bands",
    "rollouts",
    "rollout_scenes",
    "env_types",
)


@dc.dataclass
class DemoRunConfig:
    """One demonstration run. Round-trips through YAML (``yaml_dump_typed``)."""

    # "grasp" or "place".
    task: str = "grasp"
    # Episodes attempted (indices 0..episodes-1); the successful ones become demos.
    episodes: int = 10
    # Run seed; episode i's seed is episode_seed(seed, i).
    seed: int = 0
    # Object split the episodes draw from: "train", "val" or "test".
    split: str = "train"
    # Dataset directory (demo_dataset.py describes its layout).
    out: str = "out/demos"
    # Demos per shard file.
    shard_size: int = 50
    # How episodes are run in parallel.
    executor: ExecutorConfig = dc.field(default_factory=ExecutorConfig)
    # "module:function" taking an EpisodeSpec and returning an EpisodeRecord.
    episode_fn: str = DEFAULT_EPISODE_FN
    # Approach band mix: band name (datasets.episode.APPROACH_BANDS) -> share of
    # the run (any positive weights); empty: no bands (the open episodes' own
    # grasp choice and place starts).
    approach_bands: dict[str, float] = dc.field(default_factory=dict)
    # A BC2 run: the rollout dataset whose successful starts are demonstrated
    # ("": an oracle run), and how many of its first scenes (0: all; the dataset
    # must then be finished, so the episodes' starts cannot change on resume).
    rollouts: str = ""
    rollout_scenes: int = 0
    # An end-to-end run: the env types of its generated scenes, episode i's
    # env_types[i % len] (empty: not one).
    env_types: list[int] = dc.field(default_factory=list)

    def __post_init__(self):
        if self.task not in TASKS:
            raise ValueError(f"DemoRunConfig.task: {self.task!r} is not one of {TASKS}")
        if not isinstance(self.episodes, int) or self.episodes < 1:
            raise ValueError(
                f"DemoRunConfig.episodes: must be >= 1, got {self.episodes!r}"
            )
        if not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"DemoRunConfig.seed: must be >= 0, got {self.seed!r}")
        if self.split not in ("train", "val", "test"):
            raise ValueError(
                f"DemoRunConfig.split: {self.split!r} is not train, val or test"
            )
        if not isinstance(self.shard_size, int) or self.shard_size < 1:
            raise ValueError(
                f"DemoRunConfig.shard_size: must be >= 1, got {self.shard_size!r}"
            )
        if not self.out:
            raise ValueError("DemoRunConfig.out: must name a directory")
        unknown = sorted(set(self.approach_bands) - set(APPROACH_BANDS))
        if unknown:
            raise ValueError(
                f"DemoRunConfig.approach_bands: {unknown} not among "
                f"{', '.join(APPROACH_BANDS)}"
            )
        if any(not w > 0 for w in self.approach_bands.values()):
            raise ValueError(
                "DemoRunConfig.approach_bands: shares must be > 0, got "
                f"{self.approach_bands}"
            )
        if not isinstance(self.rollout_scenes, int) or self.rollout_scenes < 0:
            raise ValueError(
                "DemoRunConfig.rollout_scenes: must be >= 0, got "
                f"{self.rollout_scenes!r}"
            )
        if self.rollout_scenes and not self.rollouts:
            raise ValueError("DemoRunConfig.rollout_scenes: needs rollouts")
        if self.rollouts and self.approach_bands:
            raise ValueError(
                "DemoRunConfig: a BC2 run (rollouts) has no approach bands"
            )
        if self.rollouts and current_episode_fn(self.episode_fn) == DEFAULT_EPISODE_FN:
            raise ValueError(
                "DemoRunConfig: a BC2 run (rollouts) records with the BC2 episode "
                f"function ({BC2_EPISODE_FN}), not the oracle's"
            )
        bad = [e for e in self.env_types if e not in ENV_TYPES]
        if bad:
            raise ValueError(
                f"DemoRunConfig.env_types: {bad} not among {list(ENV_TYPES)}"
            )
        if self.env_types and (self.rollouts or self.approach_bands):
            raise ValueError(
                "DemoRunConfig: an end-to-end run (env_types) has no rollouts and "
                "no approach bands"
            )
        if self.env_types and current_episode_fn(self.episode_fn) == DEFAULT_EPISODE_FN:
            raise ValueError(
                "DemoRunConfig: an end-to-end run (env_types) records with the "
                f"end-to-end episode function ({E2E_EPISODE_FN}), not the oracle's"
            )
        if self.episode_fn.count(":") != 1:
            raise ValueError(
                f"DemoRunConfig.episode_fn: {self.episode_fn!r} is not "
                "'package.module:function'"
            )


def dump_config(config: DemoRunConfig) -> str:
    return yaml_dump_typed(config)


def load_config(path: Path) -> DemoRunConfig:
    config = load_yaml_typed(DemoRunConfig, path=path)
    return dc.replace(config, episode_fn=current_episode_fn(config.episode_fn))


def current_episode_fn(episode_fn: str) -> str:
    """The episode function's path today (MOVED_EPISODE_FNS maps moved ones)."""
    return MOVED_EPISODE_FNS.get(episode_fn, episode_fn)


def episode_seed(run_seed: int, index: int) -> int:
    """Episode ``index``'s seed: a 32-bit draw of SeedSequence(run_seed, (index,))."""
    state = np.random.SeedSequence(entropy=run_seed, spawn_key=(index,))
    return int(state.generate_state(1, dtype=np.uint32)[0])


def parse_band_mix(text: str) -> dict[str, float]:
    """``"top=1,oblique=1,horizontal=2"`` as a band mix; "" is none. Raises
    ValueError naming a malformed entry (DemoRunConfig checks the names)."""
    mix = {}
    for entry in filter(None, (e.strip() for e in text.split(","))):
        name, _, share = entry.partition("=")
        try:
            mix[name.strip()] = float(share)
        except ValueError:
            raise ValueError(
                f"approach bands: {entry!r} is not band=share (e.g. top=1)"
            ) from None
    return mix


def band_sequence(mix: dict[str, float], count: int) -> list[str]:
    """The approach bands of episodes 0..count-1 under band ``mix`` (name ->
    share; all "" when empty): each episode goes to the band furthest behind its
    share so far (ties in APPROACH_BANDS order), so every prefix of a run holds
    each band's share to within one episode."""
    if not mix:
        return [""] * count
    names = [b for b in APPROACH_BANDS if b in mix]
    total = sum(mix[b] for b in names)
    given = dict.fromkeys(names, 0)
    out = []
    for i in range(count):
        band = max(names, key=lambda b: mix[b] / total * (i + 1) - given[b])
        given[band] += 1
        out.append(band)
    return out


def episode_band(mix: dict[str, float], index: int) -> str:
    """Episode ``index``'s approach band under band ``mix`` (band_sequence)."""
    return band_sequence(mix, index + 1)[index]


def rollout_source(root: str | Path, scene: int, rollout: int) -> str:
    """An EpisodeSpec's ``source``: rollout ``rollout`` of scene ``scene`` of the
    rollout dataset at ``root``."""
    return f"{root}|{int(scene)}|{int(rollout)}"


def parse_rollout_source(source: str) -> tuple[Path, int, int]:
    """(root, scene, rollout) of a ``rollout_source``; ValueError if malformed."""
    root, _, rest = source.rpartition("|")
    root, _, scene = root.rpartition("|")
    try:
        return Path(root), int(scene), int(rest)
    except ValueError:
        raise ValueError(
            f"EpisodeSpec.source {source!r} is not ROLLOUT_DIR|scene|rollout"
        ) from None


def scene_source(env_type: int) -> str:
    """An end-to-end EpisodeSpec's ``source``: the env type of its scene."""
    return f"env{int(env_type)}"


def parse_scene_source(source: str) -> int:
    """The env type of a ``scene_source``; ValueError if malformed."""
    if not (source.startswith("env") and source[3:].isdigit()):
        raise ValueError(f"EpisodeSpec.source {source!r} is not env<type> (env3)")
    return int(source[3:])


def rollout_starts(
    root: str | Path, *, task: str, max_scenes: int = 0
) -> list[tuple[int, int]]:
    """(scene, rollout) of every successful start (success without collision; the
    camera-away negatives never are) of the rollout dataset at ``root``, in scene
    then rollout order: of its first ``max_scenes`` scenes (all of them recorded),
    or (0) of a finished dataset.

    Raises:
        ValueError: not a ``task`` rollout dataset, not finished, or a scene below
            ``max_scenes`` not yet recorded.
    """
    from w2s_drake.datasets.rollout_dataset import RolloutDataset

    ds = RolloutDataset(Path(root))
    if ds.task != task:
        raise ValueError(f"{root}: holds {ds.task} rollouts, not {task}")
    manifest = ds.manifest
    if max_scenes:
        recorded = {s["index"] for s in manifest["scenes"]}
        recorded |= {f["index"] for f in manifest["failed"]}
        missing = sorted(set(range(max_scenes)) - recorded)
        if missing:
            raise ValueError(
                f"{root}: scenes {missing[:5]}{'...' if len(missing) > 5 else ''} "
                f"of the first {max_scenes} are not recorded yet"
            )
    elif not manifest.get("complete"):
        raise ValueError(
            f"{root}: the rollout run is not finished; name how many of its first "
            "scenes to use (--rollout-scenes N)"
        )
    pairs = []
    for entry in manifest["scenes"]:
        if (max_scenes and entry["index"] >= max_scenes) or not entry["successes"]:
            continue
        record = ds.load(entry["index"])
        ok = np.asarray(record.success, bool) & ~np.asarray(record.looking_away, bool)
        pairs += [(record.index, int(k)) for k in np.flatnonzero(ok)]
    return pairs


def episode_specs(config: DemoRunConfig) -> list[EpisodeSpec]:
    """The run's N episode specs, in index order.

    Raises:
        ValueError: a BC2 run asks for more episodes than its rollouts have
            successful starts (or rollout_starts refuses the dataset).
    """
    sources = [""] * config.episodes
    if config.rollouts:
        root = Path(config.rollouts).expanduser().resolve()
        pairs = rollout_starts(root, task=config.task, max_scenes=config.rollout_scenes)
        if config.episodes > len(pairs):
            raise ValueError(
                f"--episodes {config.episodes}: {config.rollouts} has "
                f"{len(pairs)} successful starts"
            )
        sources = [rollout_source(root, *pairs[i]) for i in range(config.episodes)]
    if config.env_types:
        types = config.env_types
        sources = [scene_source(types[i % len(types)]) for i in range(config.episodes)]
    bands = band_sequence(config.approach_bands, config.episodes)
    return [
        EpisodeSpec(
            task=config.task,
            index=i,
            seed=episode_seed(config.seed, i),
            split=config.split,
            approach_band=bands[i],
            source=sources[i],
        )
        for i in range(config.episodes)
    ]


def band_counts(config: DemoRunConfig, manifest: dict) -> dict:
    """Per approach band of the run: attempted, succeeded, success_rate (empty
    without bands)."""
    if not config.approach_bands:
        return {}
    done = {i: True for s in manifest["shards"] for i in s["indices"]}
    done.update({f["index"]: False for f in manifest["failed"]})
    bands = band_sequence(config.approach_bands, max(done, default=-1) + 1)
    out = {}
    for index, ok in sorted(done.items()):
        band = out.setdefault(bands[index], {"attempted": 0, "succeeded": 0})
        band["attempted"] += 1
        band["succeeded"] += ok
    for band in out.values():
        band["success_rate"] = band["succeeded"] / band["attempted"]
    return out


def check_resumable(config: DemoRunConfig, manifest: dict) -> None:
    """Raises ValueError unless ``config`` may resume the run ``manifest`` records."""
    recorded = {i for s in manifest["shards"] for i in s["indices"]}
    recorded |= {f["index"] for f in manifest["failed"]}
    if not recorded:
        return  # nothing to keep consistent with: any run may start here
    _check_identity(config, manifest["config"])
    if max(recorded) >= config.episodes:
        raise ValueError(
            f"{config.out} already records episode {max(recorded)}; "
            f"--episodes {config.episodes} would drop it (use >= {max(recorded) + 1})"
        )


def _check_result(spec: EpisodeSpec, record: object) -> str:
    """Why the episode function's result is unusable, or "" if it is fine."""
    if not isinstance(record, EpisodeRecord):
        return f"episode function returned {type(record).__name__}, not EpisodeRecord"
    if record.spec != spec:
        return f"episode function returned the record of {record.spec}, not {spec}"
    if record.success:
        try:
            record.validate()
        except ValueError as e:
            return str(e)
    return ""


def rebuild_manifest(out_dir: Path, *, task: str, config: dict) -> dict:
    """Writes a manifest listing the good shards of a directory that lost its own.

    Failed attempts are not in shards, so they are not listed: a resumed run makes
    them again (episodes are seeded, so it gets the same outcomes). Shards that fail
    the check are moved aside as by a resuming writer.

    Returns:
        ``{"shards": [...], "demos": n, "dropped": [...]}``.

    Raises:
        DatasetLayoutError: a manifest exists, there are no shards, or two shards
            hold the same episode.
    """
    out_dir = Path(out_dir)
    if (out_dir / MANIFEST).exists():
        raise DatasetLayoutError(f"{out_dir}: has a {MANIFEST}; nothing to rebuild")
    names = sorted(
        p.name for p in out_dir.glob("shard_*.hdf5") if shard_number(p.name) is not None
    )
    if not names:
        raise DatasetLayoutError(f"{out_dir}: no shard files to rebuild from")
    manifest = new_manifest(task)
    manifest["config"] = config
    seen: dict[int, str] = {}
    for name in names:
        path = out_dir / name
        try:
            with h5py.File(path, "r") as f:
                indices = sorted(int(g.attrs["index"]) for g in f["data"].values())
        except (OSError, KeyError, RuntimeError):
            indices = []  # the check below names the problem
        for index in indices:
            if index in seen:
                raise DatasetLayoutError(
                    f"{out_dir}: demo_{index} is in both {seen[index]} and {name}"
                )
            seen[index] = name
        manifest["shards"].append(
            {
                "file": name,
                "indices": indices,
                "bytes": path.stat().st_size,
                "sha256": file_sha256(path),
            }
        )
    manifest["counts"] = count_summary(manifest)
    atomic_write_json(out_dir / MANIFEST, manifest)
    with DemoWriter(out_dir, task=task, shard_size=1, config=config) as writer:
        dropped = writer.dropped
        shards = [s["file"] for s in writer._manifest["shards"]]
        demos = len(writer.recorded)
    return {"shards": shards, "demos": demos, "dropped": dropped}


def run_demos(
    config: DemoRunConfig, *, progress: bool = False, rebuild: bool = False
) -> dict:
    """Runs (or resumes) a demonstration run; returns its summary.

    Writes ``run_config.yaml`` and the dataset into ``config.out``. Episodes whose
    function raised, or whose worker died more than ``executor.max_retries`` times,
    are recorded as failed attempts with reason ``"error: ..."``.

    Args:
        rebuild: ``config.out`` lost its manifest: rebuild it from the shards
            (rebuild_manifest) first, then resume.

    Returns:
        ``attempted``, ``succeeded``, ``failed``, ``success_rate``,
        ``failure_reasons`` (category -> count) over the whole run; ``per_band``
        (band_counts, with a band mix only); ``ran`` (episodes
        run by this call), ``wall_s`` and ``episodes_per_minute`` (of this call);
        ``dropped_shards`` (shards that failed their check and whose episodes this
        call recorded again: file, indices, problem, moved_to).

    Raises:
        ValueError: ``config.out`` holds a different run or shards without a
            manifest, is a file, or the episode function cannot be imported.
            Nothing is written then.
    """
    t0 = time.perf_counter()
    resolve(config.episode_fn)  # fail before anything is written
    out = Path(config.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r}: is a file, not a directory")
    manifest = read_manifest(out)
    if rebuild:
        if manifest is not None:
            raise DatasetLayoutError(f"{out}: has a {MANIFEST}; nothing to rebuild")
        _check_run_config(config, out)
        rebuilt = rebuild_manifest(out, task=config.task, config=dc.asdict(config))
        manifest = read_manifest(out)
    if manifest is not None:
        check_resumable(config, manifest)
    specs = episode_specs(config)  # a BC2 run's rollouts checked before writing
    output_directory(out)
    with DemoWriter(
        out, task=config.task, shard_size=config.shard_size, config=dc.asdict(config)
    ) as writer:
        atomic_write_text(out / RUN_CONFIG, dump_config(config))
        recorded = writer.recorded
        todo = [s for s in specs if s.index not in recorded]
        ran, busy_s = 0, 0.0
        try:
            results = map_unordered(
                config.episode_fn,
                todo,
                config=config.executor,
                progress=progress,
                desc=f"{config.task} demos"
                + (f" (resumed; {len(recorded)} recorded)" if recorded else ""),
            )
            for spec, outcome in results:
                ran += 1
                busy_s += outcome.seconds
                if not outcome.ok:
                    writer.add_failure(spec, f"error: {outcome.error}")
                    continue
                problem = _check_result(spec, outcome.value)
                if problem:
                    writer.add_failure(spec, f"error: {problem}")
                else:
                    writer.add(outcome.value)
        finally:
            # On an orderly stop (Ctrl-C) keep what is done; a kill -9 loses only
            # the buffered demos, which a resumed run makes again.
            done = len(writer.recorded) + writer.buffered
            writer.flush(complete=done == config.episodes)
        counts = writer.counts()
        dropped = (rebuilt["dropped"] if rebuild else []) + writer.dropped
    per_band = band_counts(config, read_manifest(out))
    wall_s = time.perf_counter() - t0
    return {
        **counts,
        **({"per_band": per_band} if per_band else {}),
        "dropped_shards": dropped,
        "ran": ran,
        "wall_s": wall_s,
        "busy_s": busy_s,
        "episodes_per_minute": 60.0 * ran / wall_s if wall_s > 0 else 0.0,
        "out": str(out),
    }


def _check_identity(config: DemoRunConfig, old: dict) -> None:
    """Raises ValueError unless ``old`` (a config as a dict) is of the same run."""
    old = dict(old)
    old["episode_fn"] = current_episode_fn(old.get("episode_fn", ""))
    # Runs from before the bands had none, from before BC2 no rollouts, and from
    # before the end-to-end runs no env types.
    old.setdefault("approach_bands", {})
    old.setdefault("rollouts", "")
    old.setdefault("rollout_scenes", 0)
    old.setdefault("env_types", [])
    new = dc.asdict(config)
    diffs = [
        f"{key} {old.get(key)!r} -> {new[key]!r}"
        for key in IDENTITY
        if old.get(key) != new[key]
    ]
    if diffs:
        raise ValueError(
            f"{config.out} holds a different run ({', '.join(diffs)}); "
            "use another --out or the same settings"
        )


def _check_run_config(config: DemoRunConfig, out: Path) -> None:
    """Raises ValueError if ``out``'s run_config.yaml is of a different run."""
    path = out / RUN_CONFIG
    if path.is_file():
        _check_identity(config, dc.asdict(load_config(path)))
