"""The methods against one another on the same scenes (shared/paper/ §4; issue 17):
one work item per (method, env type, seed, episode), run through the executor into
a resumable ``results.jsonl``, summarised into ``summary.json`` and plots.

Every method of a scene key (env type, seed, episode) runs the same scene from the
same initial configuration with the same episode seed: the scene's seed is
``scene_seed(run seed, env type, seed, episode)``, it is generated (and validated by
the oracle) once into ``scenes/`` and every method reads that file; a scene the
generator cannot make is recorded for every method as a ``no_scene`` row (an
outcome, not an error). The episode seed is the scene seed.

Layout of ``out``::

    run_config.yaml   the EvaluationConfig (yaml_dump_typed), with the weights'
                      digests: a rerun with settings that would change the results
                      is refused; more methods, env types, seeds or episodes extend
    results.jsonl     one line per episode, appended, flushed and fsynced
    scenes/           the generated scenes (env3_seed0_ep1.yaml) or why not (.txt)
    summary.json      method_summary.summarise of results.jsonl
    plots/*.png       method_summary.plot_figures of the summary
    videos/           chosen episodes filmed (method_videos.py)

Resuming (after kill -9 too): the file is read, a torn last line dropped, and the
keys with an outcome are skipped; an episode whose worker raised is an ``error``
row, left out of the rates and run again by the next run.
"""

import dataclasses as dc
import hashlib
import os
import re
import time
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from w2s_drake.evaluation.method_summary import (
    SCENE_STAGE,
    dumps_row,
    is_error,
    outcome_of,
    read_results,
    write_summary,
)
from w2s_drake.evaluation.methods import get_method
from w2s_drake.executor import ExecutorConfig, map_unordered
from w2s_drake.fileio import (
    atomic_write_text,
    load_yaml_typed,
    one_line,
    output_directory,
)
from w2s_drake.pipeline import (
    POLICY_CHECKPOINTS,
    PipelineConfig,
    PipelineScenario,
    scenario_scene,
)
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.generator import GenerationError
from w2s_drake.scenes.scene_file import load_scene

WORKER_FN = "w2s_drake.evaluation.method_evaluation:run_evaluation_item"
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
# The digests of the weights a run evaluates besides the skill's (EvaluationConfig).
MODEL_DIGESTS = (
    "affordance_weights_sha256",
    "cvae_weights_sha256",
    "bc2_ee_weights_sha256",
    "bc2_joint_weights_sha256",
    "bc_ee_weights_sha256",
    "bc_joint_weights_sha256",
)
# The policy checkpoints' roles (POLICY_CHECKPOINTS) as the messages name them.
ROLE_NAMES = {"bc2": "BC2", "e2e": "end-to-end"}
KEY = re.compile(
    r"^(?P<method>[\w.-]+)/env(?P<env>\d+)/seed(?P<seed>\d+)/ep(?P<ep>\d+)$"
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
        if self.task != "grasp":
            raise ValueError(
                f"EvaluationConfig.task: {self.task!r}: only grasp is deployed so far "
                "(place: issue 21)"
            )
        if not self.methods:
            raise ValueError("EvaluationConfig.methods: name at least one method")
        for name in self.methods:
            get_method(name)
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


def scene_seed(run_seed: int, env_type: int, seed: int, episode: int) -> int:
    """The scene's (and episode's) seed: a 32-bit draw of SeedSequence(run_seed,
    (env_type, seed, episode)), like datasets.demo_run.episode_seed; it does not
    depend on the method, the grid's size or the order episodes run in."""
    state = np.random.SeedSequence(
        entropy=run_seed, spawn_key=(env_type, seed, episode)
    )
    return int(state.generate_state(1, dtype=np.uint32)[0])


def make_key(method: str, env_type: int, seed: int, episode: int) -> str:
    return f"{method}/env{env_type}/seed{seed}/ep{episode}"


def parse_key(key: str) -> tuple[str, int, int, int]:
    """ "naive/env3/seed0/ep1" -> ("naive", 3, 0, 1)."""
    m = KEY.match(key)
    if m is None:
        raise ValueError(
            f"--key {key!r}: write method/envE/seedS/epK, e.g. naive/env3/seed0/ep1"
        )
    return m["method"], int(m["env"]), int(m["seed"]), int(m["ep"])


@dc.dataclass(frozen=True)
class EvaluationItem:
    """One episode of one method; picklable, for the executor's workers."""

    method: str
    env_type: int
    seed: int
    episode: int
    scene_seed: int
    task: str
    split: str
    # The method's pipeline settings (checkpoint paths absolute).
    pipeline: PipelineConfig
    # Where the scene is cached ("" : generate it, cache nothing).
    scenes_dir: str = ""
    # Film the episode to this MP4 ("" : no video).
    video: str = ""

    @property
    def key(self) -> str:
        return make_key(self.method, self.env_type, self.seed, self.episode)

    def identity(self) -> dict:
        """The fields every row of this item carries."""
        return {
            "key": self.key,
            "method": self.method,
            "env_type": self.env_type,
            "seed": self.seed,
            "episode": self.episode,
            "scene_seed": self.scene_seed,
            "task": self.task,
        }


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


# ------------------------------------------------------------------- the worker


def _scene_path(item: EvaluationItem) -> Path:
    return (
        Path(item.scenes_dir) / f"env{item.env_type}_seed{item.seed}_ep{item.episode}"
    )


def episode_scene(item: EvaluationItem) -> tuple[sp.SceneSpec, str]:
    """The item's scene and its file's SHA-256: read from ``scenes_dir`` if an
    earlier method generated it, else generated (oracle-validated) and written
    there first, so every method runs the scene as read from the same file.

    Raises:
        GenerationError: no valid scene for this seed (also when an earlier item
            found none: the reason is kept beside the scenes).
    """
    if not item.scenes_dir:
        scene = _generate(item)
        return scene, hashlib.sha256(sp.scene_to_yaml(scene).encode()).hexdigest()
    base = _scene_path(item)
    yaml_path, failed = base.with_suffix(".yaml"), base.with_suffix(".txt")
    if not yaml_path.is_file():
        if failed.is_file():
            raise GenerationError(failed.read_text().strip())
        try:
            scene = _generate(item)
        except GenerationError as e:
            atomic_write_text(failed, one_line(e) + "\n")
            raise
        # Two workers may write the same (deterministic) scene: the rename is atomic.
        sp.save_scene(scene, yaml_path)
    text = yaml_path.read_text()
    return load_scene(yaml_path), hashlib.sha256(text.encode()).hexdigest()


def _generate(item: EvaluationItem) -> sp.SceneSpec:
    scenario = PipelineScenario(
        env_type=item.env_type,
        seed=item.scene_seed,
        split=item.split,
        episode_seed=item.scene_seed,
        pipeline=item.pipeline,
    )
    return scenario_scene(scenario)


def run_evaluation_item(item: EvaluationItem) -> dict:
    """Runs one episode (in a worker): its scene, then the pipeline with the
    method's settings; returns the result row (a ``no_scene`` row where the scene
    cannot be generated)."""
    import torch

    from w2s_drake.pipeline import run_pipeline_episode

    # One torch thread: the machine's other core runs another episode.
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    row = item.identity()
    try:
        scene, digest = episode_scene(item)
    except GenerationError as e:
        row.update(
            success=False,
            collision=False,
            stage=SCENE_STAGE,
            failure_reason=f"no scene: {one_line(e)}",
            target="",
            scene_sha256="",
            result=None,
        )
    else:
        result = run_pipeline_episode(
            scene=scene,
            config=item.pipeline,
            seed=item.scene_seed,
            video_path=item.video or None,
        )
        row.update(
            success=result.success,
            collision=result.collision,
            stage=result.stage,
            failure_reason=result.failure_reason,
            target=scene.target.source,
            scene_sha256=digest,
            result=result.to_json(),
        )
    row["outcome"] = outcome_of(row)
    row["wall_s"] = round(time.perf_counter() - t0, 3)
    return row


def error_row(item: EvaluationItem, error: str, seconds: float) -> dict:
    """The row of an item whose worker raised or died: not an outcome."""
    return {
        **item.identity(),
        "success": False,
        "collision": False,
        "stage": "",
        "failure_reason": f"error: {error}",
        "outcome": "error",
        "error": True,
        "wall_s": round(seconds, 3),
    }


# ---------------------------------------------------------- checks and resuming


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def check_models(config: EvaluationConfig) -> EvaluationConfig:
    """Loads the skill (and the affordance model, if a method needs it) here,
    before anything is dispatched or written. Returns the config with the weights'
    digests and the skill's gripper offset resolved.

    Raises:
        ValueError: (CheckpointError) a checkpoint is missing or broken.
    """
    from w2s_drake.learning import checkpoint as ckpt
    from w2s_drake.skills.bc_policy import check_policy
    from w2s_drake.skills.start_sampler import StartDomain

    pipeline = config.pipeline
    skill = Path(pipeline.skill).expanduser()
    if not (skill / ckpt.CONFIG).is_file():
        raise ValueError(
            f"no skill checkpoint at {pipeline.skill} (train one: w2s train-skill)"
        )
    check_policy(skill, task=config.task)
    StartDomain.load(skill)
    offset = pipeline.gripper_logit_offset
    if offset is None:
        offset = ckpt.gripper_logit_offset(skill)
    pipeline = dc.replace(pipeline, gripper_logit_offset=offset)
    affordance_sha = ""
    needing = [m for m in config.methods if get_method(m).needs_affordance]
    if needing:
        from w2s_drake.affordance.affordance_model import AffordanceModel

        path = Path(pipeline.affordance).expanduser()
        if not (path / ckpt.CONFIG).is_file():
            raise ValueError(
                f"no affordance model at {pipeline.affordance} for {', '.join(needing)}"
                " (train one: w2s train-affordance; or --methods naive)"
            )
        model = AffordanceModel(path)
        if model.task not in (None, config.task):
            raise ValueError(f"{path}: is a {model.task} model, not {config.task}")
        affordance_sha = _sha256(path / ckpt.BEST_WEIGHTS)
    cvae_sha = ""
    if any(get_method(m).needs_cvae for m in config.methods):
        from w2s_drake.baselines.cvae_model import CVAEModel

        path = Path(pipeline.cvae).expanduser()
        if not (path / ckpt.CONFIG).is_file():
            raise ValueError(
                f"no CVAE at {pipeline.cvae} for cvae (train one: w2s train-baseline "
                "--method cvae)"
            )
        model = CVAEModel(path)
        if model.task not in (None, config.task):
            raise ValueError(f"{path}: is a {model.task} CVAE, not {config.task}")
        cvae_sha = _sha256(path / ckpt.BEST_WEIGHTS)
    policy_sha = {}
    for chooser, (field, role, action) in POLICY_CHECKPOINTS.items():
        if not any(get_method(m).chooser == chooser for m in config.methods):
            continue
        where = getattr(pipeline, field)
        path = Path(where).expanduser()
        if not (path / ckpt.CONFIG).is_file():
            raise ValueError(
                f"no {ROLE_NAMES[role]} policy at {where} for {chooser} (train "
                f"one: w2s train-baseline --method {chooser})"
            )
        check_policy(path, task=config.task, role=role, action=action)
        policy_sha[f"{field}_weights_sha256"] = _sha256(path / ckpt.BEST_WEIGHTS)
    return dc.replace(
        config,
        pipeline=pipeline,
        skill_weights_sha256=_sha256(skill / ckpt.BEST_WEIGHTS),
        affordance_weights_sha256=affordance_sha,
        cvae_weights_sha256=cvae_sha,
        **policy_sha,
    )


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
