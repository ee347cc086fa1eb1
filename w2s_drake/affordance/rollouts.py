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

Place: the scene is kept where place_oracle_completes' check (place_scene_check)
puts its held object into the container; the held object is then in the hand, at
the grasp that check validated and ran (OracleStart.held: X_EO, the fingers' width),
from the observation on: the observation and the starts are drawn with it in the
hand (it is robot geometry in their collision checks, it occludes the wrist camera,
and its points are in no cloud: the container is the observation's target, the
held object is neither target nor obstacle), and each rollout starts with it at
X_WE(q) @ X_EO. The record keeps X_EO, the width, its points and the container's
geometry (``SceneRollouts.held``), so a place rollout replays from its record too.
"""

import dataclasses as dc
import functools
import time
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlantConfig

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.datasets.rollout_dataset import SceneRollouts
from w2s_drake.oracles.grasp_episode import grasp_oracle_completes
from w2s_drake.oracles.oracle_start import HeldInHand
from w2s_drake.oracles.place_scene_check import generate_place_scene
from w2s_drake.planning.collision_checker import HandAttachment
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.generator import GenerationError, GeneratorConfig, generate_scene
from w2s_drake.scenes.scene_file import scene_from_yaml
from w2s_drake.skills.bc_policy import BCSkillPolicy
from w2s_drake.skills.scene_observation import (
    ObservationConfig,
    TargetNotVisibleError,
    observe_scene,
)
from w2s_drake.skills.skill_episode import SkillEpisodeRunner
from w2s_drake.skills.skill_execution import ExecutionConfig
from w2s_drake.skills.start_sampler import (
    NoStartError,
    StartDomain,
    StartSample,
    StartSampler,
    StartSamplerConfig,
)
from w2s_drake.station.outcome import ContainerGeometry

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

    def settings(self) -> dict:
        """What a scene record keeps of its work item (JSON-able)."""
        return {
            "skill": self.skill,
            "starts": self.starts,
            "away": self.away,
            "gripper_logit_offset": self.gripper_logit_offset,
            "sampler": dc.asdict(self.sampler),
            "observation": dc.asdict(self.observation),
        }

    def __post_init__(self):
        if self.task not in sp.TASKS:
            raise ValueError(f"RolloutSceneSpec.task: {self.task!r} not in {sp.TASKS}")
        if self.env_type not in sp.ENV_TYPES:
            raise ValueError(f"RolloutSceneSpec.env_type: {self.env_type!r}")
        if self.starts < 1 or self.away < 0:
            raise ValueError("RolloutSceneSpec: starts >= 1 and away >= 0")


def rollout_seed(scene_seed: int, k: int) -> int:
    """The k-th rollout's noise seed in a scene (32 bits)."""
    state = np.random.SeedSequence(entropy=scene_seed, spawn_key=(0xA1, k))
    return int(state.generate_state(1, dtype=np.uint32)[0])


@functools.lru_cache(maxsize=2)
def _skill(checkpoint: str, offset: float | None) -> BCSkillPolicy:
    # One torch thread: the other core runs another worker.
    return BCSkillPolicy(Path(checkpoint), num_threads=1, gripper_logit_offset=offset)


def validated_scene(spec: RolloutSceneSpec) -> sp.SceneSpec:
    """The grasp rollout scene: generated and kept only where the oracle completes
    it."""
    if spec.task != "grasp":
        raise ValueError("validated_scene is for grasp; place: validated_place_scene")
    return generate_scene(
        env_type=spec.env_type,
        seed=spec.seed,
        task=spec.task,
        config=GeneratorConfig(split=spec.split),
        oracle=grasp_oracle_completes,
    )


def validated_place_scene(spec: RolloutSceneSpec) -> tuple[sp.SceneSpec, HeldInHand]:
    """The place rollout scene, kept only where the place oracle puts its held
    object into the container (place_oracle_completes' check), and the held object
    in the hand as that completed run held it (generate_place_scene)."""
    return generate_place_scene(
        env_type=spec.env_type, seed=spec.seed, config=GeneratorConfig(split=spec.split)
    )


def held_record(held: HeldInHand) -> dict:
    """What a scene record keeps of the held object (JSON-able; its points apart)."""
    return {
        "X_EO": held.X_EO.GetAsMatrix4().tolist(),
        "width": float(held.width),
        # Lists, not tuples: the record is the same after a JSON round trip.
        "geometry": {
            k: list(v) if isinstance(v, tuple) else v
            for k, v in dc.asdict(held.geometry).items()
        },
    }


def held_from_json(held: dict, points_O) -> HeldInHand:
    """The held object from held_record's dict and its points in O (N, 3), m
    (held_record's inverse; a scene record or an evaluation's scene file keeps
    them)."""
    geometry = held["geometry"]
    return HeldInHand(
        width=float(held["width"]),
        points_O=np.asarray(points_O, float),
        geometry=ContainerGeometry(
            inner_half_xy=tuple(geometry["inner_half_xy"]),
            rim_z=float(geometry["rim_z"]),
            floor_z=float(geometry["floor_z"]),
            centre_xy=tuple(geometry["centre_xy"]),
        ),
        X_EO=RigidTransform(np.asarray(held["X_EO"], float)),
    )


def held_from_record(record: SceneRollouts) -> HeldInHand:
    """The held object of a place scene record (held_record's inverse)."""
    if not record.held:
        raise ValueError(
            f"scene {record.index}: a place record without its held object"
        )
    return held_from_json(record.held, record.held_points_O)


def attachment(scene: sp.SceneSpec, held: HeldInHand | None) -> HandAttachment | None:
    """The held object as the planner and the start checks carry it (None: grasp)."""
    if held is None:
        return None
    return HandAttachment(
        name=scene.require_target("the held object").name,
        X_EO=held.X_EO,
        width=float(held.width),
    )


def episode_runner(
    scene: sp.SceneSpec,
    policy,
    task: str,
    held: HeldInHand | None,
    q_build: np.ndarray,
    **kw,
) -> SkillEpisodeRunner:
    """The scene's SkillEpisodeRunner. Place: the held object in the hand at each
    run's start, built with the arm at ``q_build`` holding it
    (HeldInHand.runner_arguments)."""
    if task == "grasp":
        return SkillEpisodeRunner(scene=scene, policy=policy, task=task, **kw)
    return SkillEpisodeRunner(
        policy=policy, **{**held.runner_arguments(scene, q_build), **kw}
    )


def run_rollout_scene(
    spec: RolloutSceneSpec,
    *,
    plant: MultibodyPlantConfig | None = None,
    execution: ExecutionConfig | None = None,
    weld_obstacles: bool = False,
) -> SceneRollouts:
    """Generates, observes and rolls out one scene (see the module docstring).

    ``plant``, ``execution`` and ``weld_obstacles`` (StationConfig's) replace the
    rollouts' physics settings and skill timing (the scene's generation and oracle
    check keep theirs): for measuring
    them (scripts/tools/rollout_label_check.py). A record made with them does not
    say so and replays with the defaults: runs use the defaults.

    Raises:
        GenerationError: no oracle-validated scene for this seed.
        TargetNotVisibleError: the observation did not see the target.
        NoStartError: not one start could be sampled.
    """
    # Wall seconds per stage, and the worker's CPU seconds for the two big ones
    # (generation, rollouts): on a shared machine CPU time is what compares.
    timings: dict[str, float] = {}
    t, cpu = time.perf_counter(), time.process_time()
    policy = _skill(spec.skill, spec.gripper_logit_offset)
    if policy.task != spec.task:
        raise ValueError(f"{spec.skill} is a {policy.task} skill, not {spec.task}")
    domain = StartDomain.load(Path(spec.skill))
    if domain.task != spec.task:
        raise ValueError(
            f"{spec.skill}: its start domain is for {domain.task}, not {spec.task}"
        )
    held = None
    if spec.task == "place":
        scene, held = validated_place_scene(spec)
    else:
        scene = validated_scene(spec)
    timings["generate_s"] = time.perf_counter() - t
    timings["generate_cpu_s"] = time.process_time() - cpu

    t = time.perf_counter()
    sampler = StartSampler(
        scene=scene, domain=domain, config=spec.sampler, held=attachment(scene, held)
    )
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

    t, cpu = time.perf_counter(), time.process_time()
    # Only what is given: a place runner has its own execution (its settle).
    physics = {
        "plant": plant,
        "execution": execution,
        "weld_obstacles": weld_obstacles or None,
    }
    runner = episode_runner(
        scene,
        policy,
        spec.task,
        held,
        starts[0].q,
        **{k: v for k, v in physics.items() if v is not None},
    )
    timings["build_s"] = time.perf_counter() - t
    timings["build_cpu_s"] = time.process_time() - cpu
    t, cpu = time.perf_counter(), time.process_time()
    records: list[EpisodeRecord] = []
    for k, start in enumerate(starts):
        episode = EpisodeSpec(
            task=spec.task, index=k, seed=rollout_seed(spec.seed, k), split=spec.split
        )
        records.append(
            runner.run(spec=episode, q0=start.q, object_source=scene.target.source)
        )
    timings["rollouts_s"] = time.perf_counter() - t
    timings["rollouts_cpu_s"] = time.process_time() - cpu

    everything = starts + away
    n_away = len(away)
    return SceneRollouts(
        task=spec.task,
        index=spec.index,
        seed=spec.seed,
        env_type=spec.env_type,
        split=spec.split,
        scene_yaml=sp.scene_to_yaml(scene),
        object_source=scene.target.source,
        target_W=observation.target_W,
        obstacles_W=observation.obstacles_W,
        q_views=observation.q_views,
        q=np.array([s.q for s in everything]),
        success=np.array(
            [r.success and not r.collision for r in records] + [False] * n_away
        ),
        collision=np.array([r.collision for r in records] + [False] * n_away),
        failure_reason=[r.failure_reason for r in records] + [LOOKING_AWAY] * n_away,
        steps=np.array([r.num_steps for r in records] + [0] * n_away, np.int32),
        rollout_seed=np.array(
            [rollout_seed(spec.seed, k) for k in range(len(everything))], np.int64
        ),
        looking_away=np.arange(len(everything)) >= len(starts),
        distance_m=np.array([s.distance_m for s in everything]),
        view_angle_rad=np.array([s.view_angle_rad for s in everything]),
        target_pixels=np.array([s.target_pixels for s in everything], np.int32),
        sampling={
            "tries": report.tries,
            "accepted": report.accepted,
            "rejections": dict(report.rejections),
            "away_requested": spec.away,
            "away_accepted": n_away,
        },
        timings=timings,
        settings=spec.settings(),
        held={} if held is None else held_record(held),
        held_points_O=np.zeros((0, 3)) if held is None else held.points_O,
    )


@dc.dataclass
class SceneFailure:
    """A scene that gave no rollouts, and why (an outcome, counted and reported)."""

    reason: str


def rollout_scene_outcome(spec: RolloutSceneSpec) -> SceneRollouts | SceneFailure:
    """run_rollout_scene for a run's workers: a scene without a validated layout, a
    visible target or a start is an outcome (SceneFailure), anything else raises."""
    try:
        return run_rollout_scene(spec)
    except (GenerationError, TargetNotVisibleError, NoStartError) as e:
        return SceneFailure(f"{type(e).__name__}: {e}")


def replay_rollout(
    record: SceneRollouts, k: int, *, video_path: str | None = None
) -> EpisodeRecord:
    """Runs rollout k of a recorded scene again, from the record alone (its scene,
    start, noise seed and the skill it names)."""
    if record.looking_away[k]:
        raise ValueError(f"rollout {k} is a camera-away negative: never simulated")
    settings = record.settings
    policy = _skill(settings["skill"], settings.get("gripper_logit_offset"))
    held = held_from_record(record) if record.task == "place" else None
    runner = episode_runner(
        scene_from_yaml(record.scene_yaml),
        policy,
        record.task,
        held,
        record.q[k],
        video=bool(video_path),
    )
    episode = EpisodeSpec(
        task=record.task, index=k, seed=int(record.rollout_seed[k]), split=record.split
    )
    return runner.run(
        spec=episode,
        q0=record.q[k],
        object_source=record.object_source,
        video_path=video_path,
    )
