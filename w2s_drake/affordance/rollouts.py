"""Affordance rollouts in one scene: the learnt skill started from sampled
configurations in an oracle-validated cluttered scene, each labelled by what happened
(shared/paper/ §2.2), plus camera-away negatives labelled without simulation.

One work item is one scene (``RolloutSceneSpec``, picklable, so any executor backend
carries it): the worker generates the scene (kept only where the oracle completes
the task without collision, as the seed's §3 does), observes it once
(skills/scene_observation.py), draws the starts (skills/start_sampler.py), builds the
scene's diagram once and resets its context per start (SkillEpisodeRunner). Every
rollout replays from its record: the scene seed regenerates the scene, the start is
stored as q, and the rollout's seed seeds its sensor noise.
"""

from __future__ import annotations

import dataclasses as dc
import functools
import time
from pathlib import Path

import numpy as np

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.oracles.grasp_episode import grasp_oracle_completes
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.generator import GeneratorConfig, generate_scene
from w2s_drake.scenes.scene_file import scene_from_yaml
from w2s_drake.skills.bc_policy import BCSkillPolicy
from w2s_drake.skills.scene_observation import (
    ObservationConfig,
    SceneObservation,
    observe_scene,
)
from w2s_drake.skills.skill_episode import SkillEpisodeRunner
from w2s_drake.skills.start_sampler import (
    NoStartError,
    StartDomain,
    StartSample,
    StartSampler,
    StartSamplerConfig,
)

# The camera-away negatives' failure reason (they are never simulated).
LOOKING_AWAY = "camera looking away (not simulated)"


@dc.dataclass(frozen=True)
class RolloutSceneSpec:
    """One scene's rollouts: everything needed to (re)generate them."""

    task: str
    # Scene index in its run and its seed (scene, starts, noise).
    index: int
    seed: int
    env_type: int
    split: str
    # The skill's checkpoint directory (it holds start_domain.json).
    skill: str
    # Simulated rollouts, and camera-away negatives.
    starts: int = 10
    away: int = 2
    sampler: StartSamplerConfig = dc.field(default_factory=StartSamplerConfig)
    observation: ObservationConfig = dc.field(default_factory=ObservationConfig)
    gripper_logit_offset: float | None = None

    def __post_init__(self):
        if self.task not in sp.TASKS:
            raise ValueError(f"RolloutSceneSpec.task: {self.task!r} not in {sp.TASKS}")
        if self.env_type not in sp.ENV_TYPES:
            raise ValueError(f"RolloutSceneSpec.env_type: {self.env_type!r}")
        if self.starts < 1 or self.away < 0:
            raise ValueError("RolloutSceneSpec: starts >= 1 and away >= 0")


@dc.dataclass
class SceneRollouts:
    """What one scene's rollouts recorded. Per-rollout arrays have K entries, the
    simulated rollouts first, then the camera-away negatives."""

    spec: RolloutSceneSpec
    scene_yaml: str
    object_source: str
    observation: SceneObservation
    # (K, 7) start configurations, rad.
    q: np.ndarray
    # (K,) labels: the skill succeeded without collision (DESIGN §5).
    success: np.ndarray
    collision: np.ndarray
    failure_reason: list[str]
    # (K,) skill steps run (0 for a negative), the rollout's noise seed.
    steps: np.ndarray
    seed: np.ndarray
    # (K,) True for a camera-away negative (labelled without simulation).
    looking_away: np.ndarray
    # (K,) what the sampler measured at the start.
    distance_m: np.ndarray
    view_angle_rad: np.ndarray
    target_pixels: np.ndarray
    # The sampler's acceptance (tries and rejections by reason) and stage timings.
    sampling: dict
    timings: dict[str, float]

    @property
    def num_rollouts(self) -> int:
        return len(self.success)


def rollout_seed(scene_seed: int, k: int) -> int:
    """The k-th rollout's noise seed in a scene (32 bits)."""
    state = np.random.SeedSequence(entropy=scene_seed, spawn_key=(0xA1, k))
    return int(state.generate_state(1, dtype=np.uint32)[0])


@functools.lru_cache(maxsize=2)
def _skill(checkpoint: str, offset: float | None) -> BCSkillPolicy:
    # One torch thread: the other core runs another worker.
    return BCSkillPolicy(Path(checkpoint), num_threads=1, gripper_logit_offset=offset)


def _oracle(task: str):
    if task == "grasp":
        return grasp_oracle_completes
    raise NotImplementedError(
        "place rollouts need the place oracle's scene check and the held object's "
        "in-hand pose (issue 21); only grasp rollouts are recorded so far"
    )


def validated_scene(spec: RolloutSceneSpec) -> sp.SceneSpec:
    """The rollout scene: generated and kept only where the oracle completes it."""
    return generate_scene(
        env_type=spec.env_type,
        seed=spec.seed,
        task=spec.task,
        config=GeneratorConfig(split=spec.split),
        oracle=_oracle(spec.task),
    )


def run_rollout_scene(spec: RolloutSceneSpec) -> SceneRollouts:
    """Generates, observes and rolls out one scene (see the module docstring).

    Raises:
        GenerationError: no oracle-validated scene for this seed.
        TargetNotVisibleError: the observation did not see the target.
        NoStartError: not one start could be sampled.
    """
    timings: dict[str, float] = {}
    t = time.perf_counter()
    policy = _skill(spec.skill, spec.gripper_logit_offset)
    if policy.task != spec.task:
        raise ValueError(f"{spec.skill} is a {policy.task} skill, not {spec.task}")
    domain = StartDomain.load(Path(spec.skill))
    scene = validated_scene(spec)
    timings["generate_s"] = time.perf_counter() - t

    t = time.perf_counter()
    sampler = StartSampler(scene=scene, domain=domain, config=spec.sampler)
    observation = observe_scene(sampler.view, seed=spec.seed, config=spec.observation)
    timings["observe_s"] = time.perf_counter() - t

    t = time.perf_counter()
    rng = np.random.default_rng([spec.seed, 0x57A7])
    starts, report = sampler.sample(rng, spec.starts)
    away: list[StartSample] = []
    if spec.away:
        try:
            away, _ = sampler.sample(rng, spec.away, looking_away=True)
        except NoStartError:
            away = []  # counted: the scene records fewer negatives
    timings["sample_s"] = time.perf_counter() - t

    t = time.perf_counter()
    runner = SkillEpisodeRunner(scene=scene, policy=policy, task=spec.task)
    timings["build_s"] = time.perf_counter() - t
    t = time.perf_counter()
    records: list[EpisodeRecord] = []
    for k, start in enumerate(starts):
        episode = EpisodeSpec(
            task=spec.task, index=k, seed=rollout_seed(spec.seed, k), split=spec.split
        )
        records.append(
            runner.run(spec=episode, q0=start.q, object_source=scene.target.source)
        )
    timings["rollouts_s"] = time.perf_counter() - t

    everything = starts + away
    n_sim = len(starts)
    return SceneRollouts(
        spec=spec,
        scene_yaml=sp.scene_to_yaml(scene),
        object_source=scene.target.source,
        observation=observation,
        q=np.array([s.q for s in everything]),
        success=np.array(
            [r.success and not r.collision for r in records] + [False] * len(away)
        ),
        collision=np.array([r.collision for r in records] + [False] * len(away)),
        failure_reason=[r.failure_reason for r in records] + [LOOKING_AWAY] * len(away),
        steps=np.array([r.num_steps for r in records] + [0] * len(away), np.int32),
        seed=np.array(
            [rollout_seed(spec.seed, k) for k in range(len(everything))], np.int64
        ),
        looking_away=np.arange(len(everything)) >= n_sim,
        distance_m=np.array([s.distance_m for s in everything]),
        view_angle_rad=np.array([s.view_angle_rad for s in everything]),
        target_pixels=np.array([s.target_pixels for s in everything], np.int32),
        sampling={
            "tries": report.tries,
            "accepted": report.accepted,
            "rejections": dict(report.rejections),
            "away_requested": spec.away,
            "away_accepted": len(away),
        },
        timings=timings,
    )


def replay_rollout(
    rollouts: SceneRollouts, k: int, *, video_path: str | None = None
) -> EpisodeRecord:
    """Runs rollout k of a recorded scene again, from its record alone."""
    spec = rollouts.spec
    if rollouts.looking_away[k]:
        raise ValueError(f"rollout {k} is a camera-away negative: never simulated")
    scene = scene_from_yaml(rollouts.scene_yaml)
    policy = _skill(spec.skill, spec.gripper_logit_offset)
    runner = SkillEpisodeRunner(
        scene=scene, policy=policy, task=spec.task, video=bool(video_path)
    )
    episode = EpisodeSpec(
        task=spec.task, index=k, seed=int(rollouts.seed[k]), split=spec.split
    )
    return runner.run(
        spec=episode,
        q0=rollouts.q[k],
        object_source=rollouts.object_source,
        video_path=video_path,
    )
