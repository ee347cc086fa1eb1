"""The methods against one another on the same scenes (shared/paper/ §4; issue 17):
the grid of one work item per (method, env type, seed, episode) of one task (grasp
or place), run through the executor into a resumable ``results.jsonl``,
summarised into ``summary.json`` and plots. One code path for both tasks: the task
is a field of the config, the items and the pipeline.

Every method of a scene key (env type, seed, episode) runs the same scene (and,
placing, the same held object in the hand) from the same initial configuration
with the same episode seed (method_episode.py: the item, its scene, the worker).
The models are checked before anything runs (model_checks.py); a method that
cannot run the task yet is refused when the config is made (methods.check_task).

Layout of ``out``::

    run_config.yaml   the EvaluationConfig (yaml_dump_typed), with the weights'
                      digests: a rerun with settings that would change the results
                      is refused; more methods, env types, seeds or episodes extend
    results.jsonl     one line per episode, appended, flushed and fsynced
    scenes/           the generated scenes (env3_seed0_ep1.yaml; place: with
                      env3_seed0_ep1.held.json) or why not (.txt)
    summary.json      method_summary.summarise of results.jsonl
    plots/*.png       method_summary.plot_figures of the summary
    videos/           chosen episodes filmed (method_videos.py)

Resuming (after kill -9 too): the file is read, a torn last line dropped, and the
keys with an outcome are skipped; an episode whose worker raised is an ``error``
row, left out of the rates and run again by the next run.
"""

import dataclasses as dc
import os
import time
from pathlib import Path

from pydrake.common.yaml import yaml_dump_typed

from w2s_drake.evaluation.method_episode import (
    WORKER_FN,
    EvaluationItem,
    error_row,
    scene_seed,
)
from w2s_drake.evaluation.method_summary import (
    dumps_row,
    is_error,
    read_results,
    write_summary,
)
from w2s_drake.evaluation.methods import check_task, get_method
from w2s_drake.evaluation.model_checks import MODEL_DIGESTS, check_models
from w2s_drake.executor import ExecutorConfig, map_unordered
from w2s_drake.fileio import atomic_write_text, load_yaml_typed, output_directory
from w2s_drake.pipeline import POLICY_CHECKPOINTS, PipelineConfig
from w2s_drake.scenes import spec as sp

RUN_CONFIG = "run_config.yaml"
RESULTS = "results.jsonl"
SCENES = "scenes"
DEFAULT_METHODS = ("naive", "affordance", "affordance-privileged")
# Pipeline fields each method sets itself (methods.Method.pipeline_config).
PER_METHOD = (
    "chooser",
    "privileged_geometry",
    "skill",
    "affordance",
    "cvae",
    "bc2_ee",
    "bc2_joint",
    "bc_ee",
    "bc_joint",
)


@dc.dataclass
class EvaluationConfig:
    """One evaluation run. Round-trips through YAML (``yaml_dump_typed``)."""

    task: str = "grasp"
    # Registry names (evaluation/methods.py).
    methods: list[str] = dc.field(default_factory=lambda: list(DEFAULT_METHODS))
    env_types: list[int] = dc.field(default_factory=lambda: list(sp.ENV_TYPES))
    # The seeds over which means and stds are taken; each is its own set of scenes.
    seeds: list[int] = dc.field(default_factory=lambda: list(range(6)))
    # Episodes (scenes) per env type and seed: indices 0..episodes-1.
    episodes: int = 20
    # The run seed: with (env type, seed, episode) it gives each scene's seed.
    seed: int = 0
    # Object split of the generated scenes.
    split: str = "test"
    out: str = "out/evaluate"
    # The settings every method shares (skill and affordance checkpoints, sampler,
    # optimiser, planner); each method sets its chooser and geometry on a copy.
    pipeline: PipelineConfig = dc.field(default_factory=PipelineConfig)
    executor: ExecutorConfig = dc.field(default_factory=ExecutorConfig)
    # Set by the run: SHA-256 of the weights evaluated ("" for no affordance method).
    skill_weights_sha256: str = ""
    affordance_weights_sha256: str = ""
    # ... and of the CVAE's ("" for no cvae method), the BC2 and end-to-end
    # policies' ("" for no bc2-ee, bc2-joint, bc-ee, bc-joint method).
    cvae_weights_sha256: str = ""
    bc2_ee_weights_sha256: str = ""
    bc2_joint_weights_sha256: str = ""
    bc_ee_weights_sha256: str = ""
    bc_joint_weights_sha256: str = ""
    # "module:function" taking an EvaluationItem and returning a result row (tests
    # substitute synthetic episodes).
    worker_fn: str = WORKER_FN

    def __post_init__(self):
        if self.task not in sp.TASKS:
            raise ValueError(
                f"EvaluationConfig.task: {self.task!r} is not one of {sp.TASKS}"
            )
        if self.pipeline.task != self.task:
            raise ValueError(
                f"EvaluationConfig.pipeline.task: {self.pipeline.task!r}, the run's "
                f"task is {self.task!r} (PipelineConfig.for_task({self.task!r}))"
            )
        if not self.methods:
            raise ValueError("EvaluationConfig.methods: name at least one method")
        for name in self.methods:
            get_method(name)
        check_task(self.methods, self.task)
        bad = [e for e in self.env_types if e not in sp.ENV_TYPES]
        if bad or not self.env_types:
            raise ValueError(
                f"EvaluationConfig.env_types: {self.env_types} must be a non-empty "
                f"list of {sp.ENV_TYPES}"
            )
        if not self.seeds or any(not isinstance(s, int) or s < 0 for s in self.seeds):
            raise ValueError(
                f"EvaluationConfig.seeds: {self.seeds} must be integers >= 0"
            )
        if not isinstance(self.episodes, int) or self.episodes < 1:
            raise ValueError(
                f"EvaluationConfig.episodes: must be >= 1, got {self.episodes!r}"
            )
        if self.split not in ("train", "val", "test"):
            raise ValueError(f"EvaluationConfig.split: {self.split!r}")
        if not self.out:
            raise ValueError("EvaluationConfig.out: must name a directory")


def parse_range(text: str, what: str) -> list[int]:
    """ "1-6", "1,3,5" or "2" -> integers (``what`` names the option in errors)."""
    out: list[int] = []
    try:
        for part in text.split(","):
            lo, _, hi = part.strip().partition("-")
            out += list(range(int(lo), int(hi or lo) + 1))
    except ValueError:
        raise ValueError(f"{what} {text!r}: write e.g. 0-5 or 0,2,4") from None
    if not out:
        raise ValueError(f"{what} {text!r}: names nothing")
    return list(dict.fromkeys(out))


def _absolute(path: str) -> str:
    return str(Path(path).expanduser().resolve())


def method_item(
    config: EvaluationConfig,
    method: str,
    env_type: int,
    seed: int,
    episode: int,
    *,
    video: str = "",
) -> EvaluationItem:
    """The work item of one key of ``config``."""
    pipeline = get_method(method).pipeline_config(config.pipeline)
    pipeline.skill = _absolute(pipeline.skill)
    pipeline.affordance = _absolute(pipeline.affordance)
    pipeline.cvae = _absolute(pipeline.cvae)
    for field, _, _ in POLICY_CHECKPOINTS.values():
        setattr(pipeline, field, _absolute(getattr(pipeline, field)))
    return EvaluationItem(
        method=method,
        env_type=env_type,
        seed=seed,
        episode=episode,
        scene_seed=scene_seed(config.seed, env_type, seed, episode),
        task=config.task,
        split=config.split,
        pipeline=pipeline,
        scenes_dir=_absolute(str(Path(config.out) / SCENES)),
        video=video,
    )


def work_items(config: EvaluationConfig) -> list[EvaluationItem]:
    """The run's items, the methods of one scene back to back (so the scene is
    generated once and read by the others)."""
    return [
        method_item(config, method, env_type, seed, episode)
        for seed in config.seeds
        for episode in range(config.episodes)
        for env_type in config.env_types
        for method in config.methods
    ]


# ---------------------------------------------------------- checks and resuming


def _shared_pipeline(config: EvaluationConfig) -> dict:
    shared = dc.asdict(config.pipeline)
    for name in PER_METHOD:
        shared.pop(name)
    return shared


def check_resumable(
    config: EvaluationConfig, old: EvaluationConfig
) -> EvaluationConfig:
    """Refuses a config whose results would not be comparable with those in the
    directory; returns ``config`` keeping the old affordance and CVAE digests where
    this run needs none (so a later run with other weights is still refused)."""
    diffs = [
        f"{name} {getattr(old, name)!r} -> {getattr(config, name)!r}"
        for name in ("task", "seed", "split", "skill_weights_sha256", "worker_fn")
        if getattr(old, name) != getattr(config, name)
    ]
    for name in MODEL_DIGESTS:
        new_sha, old_sha = getattr(config, name), getattr(old, name)
        if new_sha and old_sha and new_sha != old_sha:
            diffs.append(f"{name} {old_sha!r} -> {new_sha!r}")
    old_shared, new_shared = _shared_pipeline(old), _shared_pipeline(config)
    diffs += [
        f"pipeline.{k} {old_shared[k]!r} -> {new_shared[k]!r}"
        for k in new_shared
        if old_shared.get(k) != new_shared[k]
    ]
    if diffs:
        raise ValueError(
            f"{config.out} holds an evaluation with other settings ({'; '.join(diffs)})"
            ": use another --out or the same settings"
        )
    return dc.replace(
        config,
        **{name: getattr(config, name) or getattr(old, name) for name in MODEL_DIGESTS},
    )


def read_run_config(out: Path) -> EvaluationConfig | None:
    """The run config saved in ``out``, or None if there is none."""
    path = Path(out) / RUN_CONFIG
    if not path.is_file():
        return None
    return load_yaml_typed(EvaluationConfig, path=path)


def evaluate(config: EvaluationConfig, *, progress: bool = False) -> dict:
    """Runs (or resumes) the evaluation; writes results, summary and plots.

    Returns:
        ``{"summary", "ran", "errors" (key -> error of this call), "wall_s",
        "episodes_per_minute", "repaired"}``.

    Raises:
        ValueError: a checkpoint is missing or broken, ``out`` is a file, holds an
            evaluation with other settings, or another run is writing it.
    """
    from w2s_drake.datasets.manifest import lock_directory

    t0 = time.perf_counter()
    config = check_models(config)
    out = Path(config.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r}: is a file, not a directory")
    old = read_run_config(out)
    if old is not None:
        config = check_resumable(config, old)
    out = output_directory(out)
    lock = lock_directory(out)
    try:
        atomic_write_text(out / RUN_CONFIG, yaml_dump_typed(config))
        path = out / RESULTS
        rows, lines, torn = read_results(path)
        # Rewritten without a torn tail (and with a final newline) before appending.
        atomic_write_text(path, "".join(line + "\n" for line in lines))
        done = {r["key"] for r in rows if not is_error(r)}
        todo = [item for item in work_items(config) if item.key not in done]
        errors: dict[str, str] = {}
        desc = f"{config.task} evaluation" + (f" ({len(done)} done)" if done else "")
        with path.open("a") as f:
            for item, outcome in map_unordered(
                config.worker_fn,
                todo,
                config=config.executor,
                progress=progress,
                desc=desc,
            ):
                if outcome.ok:
                    row = {**outcome.value, **item.identity()}
                else:
                    row = error_row(item, outcome.error, outcome.seconds)
                    errors[item.key] = outcome.error
                f.write(dumps_row(row) + "\n")
                f.flush()
                os.fsync(f.fileno())
                rows.append(row)
        summary = write_summary(out, rows)
    finally:
        os.close(lock)
    wall_s = time.perf_counter() - t0
    ran = len(todo)
    return {
        "summary": summary,
        "ran": ran,
        "errors": errors,
        "repaired": torn,
        "wall_s": wall_s,
        "episodes_per_minute": 60 * ran / wall_s if wall_s > 0 else 0.0,
    }


def summarise_directory(out: Path) -> dict:
    """summary.json and plots of ``out`` again, from its results.jsonl alone."""
    path = Path(out) / RESULTS
    if not path.is_file():
        raise ValueError(f"{out}: no {RESULTS} (run w2s evaluate --out {out} first)")
    rows, _, _ = read_results(path)
    return write_summary(Path(out), rows)
