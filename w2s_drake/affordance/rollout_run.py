"""A rollout run: N scenes evenly over the env types, K sampled starts each (plus
camera-away negatives), in parallel through the executor, into a resumable rollout
dataset (datasets/rollout_dataset.py).

Scene ``i`` has env type ``env_types[i % len(env_types)]`` and the seed
``episode_seed(run_seed, i)``: the sample depends on the run seed only, not on the
backend, the worker count or the order scenes finish in, and a run with more scenes
extends one with fewer. Running the same config into the same directory again resumes
it; a config that would change what is recorded (task, skill weights, seed, split,
env types, starts, sampler or observation settings) is refused. A scene whose worker
raised (a bug, not an outcome) is reported as an error and not recorded, so a resumed
run tries it again.
"""

import dataclasses as dc
import hashlib
import time
from pathlib import Path
from typing import Optional

from pydrake.common.yaml import yaml_dump_typed

from w2s_drake.affordance.rollouts import RolloutSceneSpec, SceneFailure
from w2s_drake.datasets.demo_run import episode_seed
from w2s_drake.datasets.rollout_dataset import (
    RolloutWriter,
    SceneRollouts,
    read_manifest,
)
from w2s_drake.executor import ExecutorConfig, map_unordered
from w2s_drake.fileio import atomic_write_text
from w2s_drake.learning.checkpoint import gripper_logit_offset
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.bc_policy import check_policy
from w2s_drake.skills.scene_observation import ObservationConfig
from w2s_drake.skills.start_sampler import StartDomain, StartSamplerConfig

WORKER_FN = "w2s_drake.affordance.rollouts:rollout_scene_outcome"
RUN_CONFIG = "run_config.yaml"
IDENTITY = (
    "task",
    "skill_weights_sha256",
    "seed",
    "split",
    "env_types",
    "starts_per_scene",
    "away_per_scene",
    "sampler",
    "observation",
    "gripper_logit_offset",
)


@dc.dataclass
class RolloutRunConfig:
    """One rollout run. Round-trips through YAML (``yaml_dump_typed``)."""

    task: str = "grasp"
    # The learnt skill's checkpoint directory (with start_domain.json).
    skill: str = "models/skills/grasp_cpu"
    # Scenes (indices 0..scenes-1), simulated starts and camera-away negatives each.
    # 20 starts (was 10) amortise a scene's generation, oracle check and
    # observation (measured: 8-24 CPU s a scene against 4.8 a rollout, so about
    # 14 % more rollouts per CPU second than at 10) and give a scene about 2.6
    # successes instead of 1.3 at the skill's 13 %, for half as many scenes per
    # rollout (docs/affordance.md, "Rollout speed"); 4 negatives keep their share.
    scenes: int = 12
    starts_per_scene: int = 20
    away_per_scene: int = 4
    env_types: list[int] = dc.field(default_factory=lambda: list(sp.ENV_TYPES))
    split: str = "train"
    seed: int = 0
    out: str = "out/rollouts"
    sampler: StartSamplerConfig = dc.field(default_factory=StartSamplerConfig)
    observation: ObservationConfig = dc.field(default_factory=ObservationConfig)
    executor: ExecutorConfig = dc.field(default_factory=ExecutorConfig)
    # None: the checkpoint's own (its gripper.json), as evaluated.
    gripper_logit_offset: Optional[float] = None
    # Set by run_rollouts: the skill's best weights' SHA-256 (the run's identity).
    skill_weights_sha256: str = ""
    # "module:function" taking a RolloutSceneSpec and returning SceneRollouts or
    # SceneFailure (tests substitute synthetic scenes).
    worker_fn: str = WORKER_FN

    def __post_init__(self):
        if self.task not in sp.TASKS:
            raise ValueError(f"RolloutRunConfig.task: {self.task!r} not in {sp.TASKS}")
        for name in ("scenes", "starts_per_scene"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 1:
                raise ValueError(f"RolloutRunConfig.{name}: must be an integer >= 1")
        if not isinstance(self.away_per_scene, int) or self.away_per_scene < 0:
            raise ValueError("RolloutRunConfig.away_per_scene: must be >= 0")
        bad = [e for e in self.env_types if e not in sp.ENV_TYPES]
        if bad or not self.env_types:
            raise ValueError(
                f"RolloutRunConfig.env_types: {self.env_types} must be a non-empty "
                f"list of {sp.ENV_TYPES}"
            )
        if self.split not in ("train", "val", "test"):
            raise ValueError(f"RolloutRunConfig.split: {self.split!r}")
        if not self.out:
            raise ValueError("RolloutRunConfig.out: must name a directory")


def parse_env_types(text: str) -> list[int]:
    """ "1-6", "1,3,5" or "2" -> env types."""
    out: list[int] = []
    try:
        for part in text.split(","):
            lo, _, hi = part.strip().partition("-")
            out += list(range(int(lo), int(hi or lo) + 1))
    except ValueError:
        raise ValueError(f"--env-types {text!r}: write e.g. 1-6 or 1,3,5") from None
    return out


def _weights_sha256(skill: Path) -> str:
    path = skill / "best_weights.safetensors"
    return hashlib.sha256(path.read_bytes()).hexdigest()


def check_skill(config: RolloutRunConfig) -> RolloutRunConfig:
    """Loads the skill in this process before any scene is dispatched: it exists, is
    a checkpoint of the run's task and has its start domain. Returns the config
    with the weights' digest and the gripper offset resolved."""
    skill = Path(config.skill)
    if not skill.is_dir():
        raise FileNotFoundError(f"--skill {config.skill}: no such checkpoint directory")
    check_policy(skill, task=config.task)
    domain = StartDomain.load(skill)
    if domain.task != config.task:
        raise ValueError(
            f"--skill {config.skill}: its start_domain.json is for {domain.task}, "
            f"not {config.task}"
        )
    offset = config.gripper_logit_offset
    if offset is None:
        offset = gripper_logit_offset(skill)
    return dc.replace(
        config, gripper_logit_offset=offset, skill_weights_sha256=_weights_sha256(skill)
    )


def scene_specs(config: RolloutRunConfig) -> list[RolloutSceneSpec]:
    """The run's work items, in index order."""
    return [
        RolloutSceneSpec(
            task=config.task,
            index=i,
            seed=episode_seed(config.seed, i),
            env_type=config.env_types[i % len(config.env_types)],
            split=config.split,
            skill=config.skill,
            starts=config.starts_per_scene,
            away=config.away_per_scene,
            sampler=config.sampler,
            observation=config.observation,
            gripper_logit_offset=config.gripper_logit_offset,
        )
        for i in range(config.scenes)
    ]


def check_resumable(config: RolloutRunConfig, manifest: dict) -> None:
    old, new = manifest["config"], dc.asdict(config)
    diffs = [
        f"{k} {old.get(k)!r} -> {new[k]!r}" for k in IDENTITY if old.get(k) != new[k]
    ]
    if diffs:
        raise ValueError(
            f"{config.out} holds a different run ({'; '.join(diffs)}); use another "
            "--out or the same settings"
        )
    recorded = [s["index"] for s in manifest["scenes"]]
    recorded += [f["index"] for f in manifest["failed"]]
    if recorded and max(recorded) >= config.scenes:
        raise ValueError(
            f"{config.out} already records scene {max(recorded)}; --scenes "
            f"{config.scenes} would drop it (use >= {max(recorded) + 1})"
        )


def run_rollouts(config: RolloutRunConfig, *, progress: bool = False) -> dict:
    """Runs (or resumes) a rollout run; returns the dataset's counts plus ``ran``,
    ``errors`` (scene index -> error, not recorded), ``wall_s`` and
    ``rollouts_per_minute`` of this call."""
    t0 = time.perf_counter()
    config = check_skill(config)
    out = Path(config.out)
    manifest = read_manifest(out)
    if manifest is not None:
        check_resumable(config, manifest)
    errors: dict[int, str] = {}
    ran = simulated = 0
    with RolloutWriter(out, task=config.task, config=dc.asdict(config)) as writer:
        atomic_write_text(out / RUN_CONFIG, yaml_dump_typed(config))
        for line in writer.repairs:
            print(f"w2s rollouts: {line}")
        recorded = writer.recorded
        todo = [s for s in scene_specs(config) if s.index not in recorded]
        results = map_unordered(
            config.worker_fn,
            todo,
            config=config.executor,
            progress=progress,
            desc=f"{config.task} rollouts (scenes)"
            + (f" (resumed; {len(recorded)} recorded)" if recorded else ""),
        )
        for spec, outcome in results:
            ran += 1
            if not outcome.ok:
                errors[spec.index] = outcome.error
            elif isinstance(outcome.value, SceneFailure):
                writer.add_failure(
                    index=spec.index,
                    seed=spec.seed,
                    env_type=spec.env_type,
                    reason=outcome.value.reason,
                )
            elif isinstance(outcome.value, SceneRollouts):
                writer.add(outcome.value)
                simulated += int((~outcome.value.looking_away).sum())
            else:
                errors[spec.index] = f"worker returned {type(outcome.value).__name__}"
        complete = len(writer.recorded) == config.scenes
        writer.finish(complete=complete)
        counts = writer.counts()
    wall_s = time.perf_counter() - t0
    return {
        **counts,
        "complete": complete,
        "ran": ran,
        "errors": errors,
        "wall_s": wall_s,
        "rollouts_per_minute": 60 * simulated / wall_s if wall_s > 0 else 0.0,
    }
