"""The deployed pipeline (shared/paper/ §2.3): observe the scene, choose where to
start the unchanged skill, reach that start without collision, run the skill.

``run_pipeline_episode(scene=..., config=..., seed=...)`` reads top to bottom, one
step per stage:

1. **observe**: the wrist camera's views of the target fused into target and
   obstacle clouds (skills/scene_observation.py, the same procedure as the
   affordance rollouts), in the true scene;
2. **know**: the geometry the robot plans against, by default the perceived scene
   built from those clouds (skills/perceived_scene.py), or with
   ``privileged_geometry`` the scene's own meshes, as the seed's simulation did;
3. **choose**: ``starts`` starts from the start sampler in that geometry, then, for
   the method (``chooser="affordance"``), the start-configuration program
   (optimisation/start_configuration.py) maximises the affordance model's score from
   them; the naive baseline (``chooser="naive"``) takes the sampler's starts as they
   are; the generative baseline (``chooser="cvae"``) samples starts from its CVAE for
   the observation and keeps those that pass the sampler's checks
   (baselines/cvae_chooser.py);
   the BC2 baselines (``chooser="bc2-ee"`` / ``"bc2-joint"``) have no stages 1-4:
   their policy drives the arm from the initial configuration until it signals the
   hand-over, then the skill runs, in one diagram (``run_bc2_episode``);
4. **reach**: the planner (planning/planner.py) from the initial configuration to
   the best start; where it cannot, the next best start is tried;
5. **skill**: one Drake diagram (station/diagrams.MakeSkillDiagram with a
   PipelineSupervisor) follows the reach, then runs the skill's SkillExecutor from
   the start, with the ContactMonitor judging the whole episode on the true
   geometry (DESIGN §5).

Every failure is an outcome with a reason (``PipelineResult.failure_reason`` and the
``stage`` it happened in), never a traceback: no visible target, no start, no
feasible optimised start, no reachable start, a collision, a dropped object.
"""

# No ``from __future__ import annotations``: Drake's YAML reader needs real types.
import dataclasses as dc
import functools
import re
import time
from pathlib import Path

import numpy as np

from w2s_drake import shipped_path
from w2s_drake.affordance.scorer import AffordanceScorer
from w2s_drake.baselines.bc2_policy import NO_HANDOVER, HandoverPolicy, handover_step
from w2s_drake.baselines.cvae_chooser import CVAEChooserConfig, choose_cvae_starts
from w2s_drake.datasets.episode import EpisodeSpec
from w2s_drake.optimisation.start_configuration import (
    SolveStartConfiguration,
    StartOptimiserConfig,
)
from w2s_drake.planning.planner import MakePandaCollisionChecker, plan
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.kinematic_view import KinematicView, without_held_object
from w2s_drake.skills.perceived_scene import PerceivedScene, PerceivedSceneConfig
from w2s_drake.skills.scene_observation import (
    ObservationConfig,
    SceneObservation,
    TargetNotVisibleError,
    observe_scene,
)
from w2s_drake.skills.skill_episode import SkillEpisodeRunner
from w2s_drake.skills.skill_execution import ExecutionConfig
from w2s_drake.skills.start_sampler import (
    NoStartError,
    StartDomain,
    StartSampler,
    StartSamplerConfig,
)

CHOOSERS = ("affordance", "naive", "cvae", "bc2-ee", "bc2-joint")
# The choosers that are a BC2 policy (reach and hand-over learnt), not a start.
BC2_CHOOSERS = ("bc2-ee", "bc2-joint")
# The stages a result names, in order.
STAGES = ("observe", "know", "choose", "reach", "skill")


@dc.dataclass
class PipelineConfig:
    """Everything one deployed episode depends on besides the scene and seed."""

    task: str = "grasp"
    # The skill's checkpoint directory (it holds start_domain.json).
    skill: str = "models/skills/grasp_cpu"
    # The affordance model's checkpoint directory (chooser "affordance").
    affordance: str = "models/affordance/grasp_cpu"
    # The generative baseline's CVAE checkpoint directory (chooser "cvae").
    cvae: str = "models/baselines/cvae_grasp_cpu"
    # The BC2 baselines' policy checkpoints (choosers "bc2-ee", "bc2-joint"), and
    # the steps at 30 Hz their policy has to signal the hand-over.
    bc2_ee: str = "models/baselines/bc2_ee_grasp_cpu"
    bc2_joint: str = "models/baselines/bc2_joint_grasp_cpu"
    bc2_max_steps: int = 300
    # "affordance" (the method), "naive" (the sampler's start), "cvae" (the
    # generative baseline's samples), "bc2-ee" / "bc2-joint" (a BC2 policy).
    chooser: str = "affordance"
    # Starts drawn by the sampler: the optimiser's initial guesses.
    starts: int = 3
    # Plan against the scene's own meshes instead of the perceived geometry.
    privileged_geometry: bool = False
    # The arm's configuration when the episode begins, rad.
    q_initial: list[float] = dc.field(default_factory=lambda: list(panda.Q_HOME))
    # The skill's gripper logit offset (None: the checkpoint's gripper.json).
    gripper_logit_offset: float | None = None
    observation: ObservationConfig = dc.field(default_factory=ObservationConfig)
    perceived: PerceivedSceneConfig = dc.field(default_factory=PerceivedSceneConfig)
    sampler: StartSamplerConfig = dc.field(default_factory=StartSamplerConfig)
    optimiser: StartOptimiserConfig = dc.field(default_factory=StartOptimiserConfig)
    cvae_chooser: CVAEChooserConfig = dc.field(default_factory=CVAEChooserConfig)
    planner: PlannerConfig = dc.field(default_factory=PlannerConfig)

    def __post_init__(self):
        if self.task not in sp.TASKS:
            raise ValueError(f"PipelineConfig.task: {self.task!r} not in {sp.TASKS}")
        if self.chooser not in CHOOSERS:
            raise ValueError(
                f"PipelineConfig.chooser: {self.chooser!r} not in {CHOOSERS}"
            )
        if self.bc2_max_steps < 1:
            raise ValueError(
                f"PipelineConfig.bc2_max_steps: must be >= 1, got {self.bc2_max_steps}"
            )
        if self.starts < 1:
            raise ValueError(f"PipelineConfig.starts: must be >= 1, got {self.starts}")
        if len(self.q_initial) != 7:
            raise ValueError("PipelineConfig.q_initial: need 7 joint angles (rad)")

    def with_shipped_paths(self) -> "PipelineConfig":
        """A copy whose checkpoint paths are found from any working directory
        (w2s_drake.shipped_path: a relative path not found here is the repo's)."""
        return dc.replace(
            self,
            skill=shipped_path(self.skill),
            affordance=shipped_path(self.affordance),
            cvae=shipped_path(self.cvae),
            bc2_ee=shipped_path(self.bc2_ee),
            bc2_joint=shipped_path(self.bc2_joint),
        )


@dc.dataclass
class PipelineScenario:
    """A deployed episode as data (the files in diagrams/, read with Drake's
    ``yaml_load_typed`` through ``load_scenario``)."""

    # A scene file (YAML, as `w2s scene` writes); empty: generate one.
    scene_file: str = ""
    # The generated scene: env type (1-6), seed and object split; the generator
    # keeps it only where the oracle completes the task (shared/paper/ §3).
    env_type: int = 3
    seed: int = 0
    split: str = "test"
    # Your own target mesh in the generated scene (empty: a library object).
    target_mesh: str = ""
    # The episode's seed (observation, sampler, planner, sensor noise).
    episode_seed: int = 0
    pipeline: PipelineConfig = dc.field(default_factory=PipelineConfig)


def load_scenario(path: str | Path) -> PipelineScenario:
    """A PipelineScenario from a YAML file; a one-line ValueError naming the bad
    field otherwise."""
    from w2s_drake.fileio import load_yaml_typed

    return load_yaml_typed(PipelineScenario, path=path)


def scenario_scene(scenario: PipelineScenario) -> sp.SceneSpec:
    """The scenario's scene: its file, or generated and oracle-validated."""
    from w2s_drake.oracles.grasp_episode import grasp_oracle_completes
    from w2s_drake.scenes.generator import GeneratorConfig, generate_scene
    from w2s_drake.scenes.scene_file import load_scene

    if scenario.scene_file:
        if scenario.target_mesh:
            raise ValueError("a scenario has a scene_file or a target_mesh, not both")
        return load_scene(Path(scenario.scene_file).expanduser())
    if scenario.pipeline.task != "grasp":
        raise NotImplementedError("only grasp scenes are deployed so far (issue 21)")
    return generate_scene(
        env_type=scenario.env_type,
        seed=scenario.seed,
        task=scenario.pipeline.task,
        config=GeneratorConfig(split=scenario.split, target_mesh=scenario.target_mesh),
        oracle=grasp_oracle_completes,
    )


@dc.dataclass
class PipelineResult:
    """One deployed episode: the outcome, the chosen start and where time went."""

    success: bool
    collision: bool
    # "" on success; else why, and the stage it happened in (one of STAGES).
    failure_reason: str
    stage: str
    # The start reached (7, rad), its score and logit from the affordance model
    # (NaN for the naive and cvae choosers), its negative ELBO under the CVAE
    # (chooser "cvae", nats; NaN otherwise), and which candidate it was (0: the
    # best).
    q_start: list[float] | None = None
    score: float = float("nan")
    logit: float = float("nan")
    nelbo: float = float("nan")
    candidate: int = -1
    # The model's score of the configuration the arm reached, read in the diagram
    # at the hand-over (AffordanceScorer; NaN without a model).
    reached_score: float = float("nan")
    # The optimiser's result (StartResult.to_json) and the plan's summary.
    optimiser: dict | None = None
    plan: dict | None = None
    # Sampler's report, observation's pixel counts, perceived boxes.
    sampling: str = ""
    observed_target_points: int = 0
    perceived_boxes: int = 0
    # Skill steps at 30 Hz, simulated seconds (reach included) and when the skill
    # took over, s; a BC2 policy's steps before its hand-over (-1: it never did).
    steps: int = 0
    reach_steps: int = 0
    sim_s: float = 0.0
    handover_s: float = 0.0
    # Wall time per stage, s (STAGES, plus "build" of the simulation diagram).
    wall_s: dict = dc.field(default_factory=dict)
    video: str = ""

    def to_json(self) -> dict:
        return dc.asdict(self)


@functools.lru_cache(maxsize=2)
def _skill(checkpoint: str, offset: float | None):
    from w2s_drake.skills.bc_policy import BCSkillPolicy

    return BCSkillPolicy(Path(checkpoint), gripper_logit_offset=offset)


@functools.lru_cache(maxsize=2)
def _bc2(checkpoint: str, action: str):
    from w2s_drake.skills.bc_policy import check_policy

    return check_policy(
        Path(checkpoint), task=None, role="bc2", action=action, gripper_logit_offset=0.0
    )


@functools.lru_cache(maxsize=2)
def _affordance(checkpoint: str):
    from w2s_drake.affordance.affordance_model import AffordanceModel

    return AffordanceModel(Path(checkpoint))


@functools.lru_cache(maxsize=2)
def _cvae(checkpoint: str):
    from w2s_drake.baselines.cvae_model import CVAEModel

    return CVAEModel(Path(checkpoint))


def _candidates(config, view, sampler_starts, observation, model, result):
    """The starts to try, best first: (q, logit) pairs."""
    if config.chooser == "naive":
        return [(s.q, float("nan")) for s in sampler_starts]
    encoding = model.encode(observation.target_W, observation.obstacles_W)
    solved = SolveStartConfiguration(
        view=view,
        model=model,
        encoding=encoding,
        initial=[s.q for s in sampler_starts],
        config=config.optimiser,
    )
    result.optimiser = solved.to_json()
    feasible = sorted(
        (s for s in solved.starts if s["feasible"]), key=lambda s: -s["logit"]
    )
    if not feasible:
        raise _StageError("choose", solved.reason)
    return [(s["q"], s["logit"]) for s in feasible]


def _clear_of_robot(
    known: sp.SceneSpec, q_initial: np.ndarray, planner: PlannerConfig
) -> sp.SceneSpec:
    """The perceived scene without the voxel boxes that the arm at its initial
    configuration already occupies: a cell is up to one voxel larger than what was
    seen, so near the hand it can reach into the robot, which is certainly free
    space there (and the station refuses a scene that starts interpenetrating)."""
    checker = MakePandaCollisionChecker(
        scene=known, config=dc.replace(planner, clearance=1e-3)
    )
    hit = {
        name
        for pair in checker.colliding_pairs(q_initial)
        for name in re.findall(r"\bvoxels_\d+\b", f"{pair[0]} {pair[1]}")
    }
    if not hit:
        return known
    return dc.replace(
        known, structure=[o for o in known.structure if o.name not in hit]
    )


def known_scene(
    scene: sp.SceneSpec, observation: SceneObservation, config: PipelineConfig
) -> sp.SceneSpec:
    """What the robot plans against: the scene's own meshes with
    ``config.privileged_geometry``, else the perceived scene (the observation's
    clouds as voxel boxes, those the arm occupies at ``config.q_initial`` dropped)."""
    if config.privileged_geometry:
        return scene
    known = PerceivedScene(
        scene=scene,
        target_W=observation.target_W,
        obstacles_W=observation.obstacles_W,
        config=config.perceived,
    )
    return _clear_of_robot(known, np.asarray(config.q_initial, float), config.planner)


class _StageError(Exception):
    def __init__(self, stage: str, reason: str):
        super().__init__(reason)
        self.stage, self.reason = stage, reason


def run_pipeline_episode(
    *,
    scene: sp.SceneSpec,
    config: PipelineConfig | None = None,
    seed: int = 0,
    video_path: str | None = None,
    model=None,
    policy=None,
    meshcat=None,
    cvae=None,
    bc2=None,
) -> PipelineResult:
    """Runs one deployed episode in ``scene`` (see the module docstring).

    Args:
        scene: the true scene (its target is the object to grasp).
        config: the pipeline's settings (default PipelineConfig()).
        seed: seeds the observation's noise, the sampler, the planner and the
            episode's sensor noise.
        video_path: film the episode (reach and skill) to this MP4.
        meshcat: a pydrake Meshcat to draw the episode (reach and skill) in; the
            recording is published there for replay when it ends.
        model, policy, cvae, bc2: an AffordanceModel, skill policy, CVAEModel and
            BC2 policy to use instead of the checkpoints the config names (tests,
            evaluation workers).
    """
    config = (config or PipelineConfig()).with_shipped_paths()
    if config.task != "grasp":
        raise NotImplementedError(
            "the place pipeline needs the held object's in-hand pose at the start "
            "(issue 21); only grasp episodes are deployed so far"
        )
    if scene.task != config.task:
        raise ValueError(f"the scene is for {scene.task}, the pipeline {config.task}")
    scene.require_target("the pipeline")
    wall: dict[str, float] = {}
    result = PipelineResult(success=False, collision=False, failure_reason="", stage="")
    result.wall_s = wall
    rng = np.random.default_rng([seed, 0x9199])
    policy = policy or _skill(config.skill, config.gripper_logit_offset)
    if policy.task != config.task:
        raise ValueError(f"{config.skill} is a {policy.task} skill, not {config.task}")
    if config.chooser in BC2_CHOOSERS:
        return run_bc2_episode(
            scene=scene,
            config=config,
            seed=seed,
            policy=policy,
            bc2=bc2,
            video_path=video_path,
            meshcat=meshcat,
        )
    if config.chooser == "affordance" and model is None:
        model = _affordance(config.affordance)
    if config.chooser == "cvae" and cvae is None:
        cvae = _cvae(config.cvae)
    domain = StartDomain.load(Path(config.skill))
    q_initial = np.asarray(config.q_initial, float)
    stage = "observe"
    try:
        # 1. Observe the true scene with the wrist camera.
        t = time.perf_counter()
        true_view = KinematicView(scene=scene, margin_m=config.sampler.margin_m)
        try:
            observation = observe_scene(true_view, seed=seed, config=config.observation)
        except TargetNotVisibleError as e:
            raise _StageError("observe", str(e)) from None
        result.observed_target_points = observation.target_raw_count
        wall["observe"] = time.perf_counter() - t

        # 2. The geometry the robot plans against.
        stage, t = "know", time.perf_counter()
        known = known_scene(scene, observation, config)
        if not config.privileged_geometry:
            result.perceived_boxes = len(known.structure)
        sampler = StartSampler(scene=known, domain=domain, config=config.sampler)
        wall["know"] = time.perf_counter() - t

        # 3. Choose the start.
        stage, t = "choose", time.perf_counter()
        nelbos = []
        try:
            if config.chooser == "cvae":
                choice = choose_cvae_starts(
                    model=cvae,
                    sampler=sampler,
                    target_W=observation.target_W,
                    obstacles_W=observation.obstacles_W,
                    keep=config.starts,
                    rng=rng,
                    config=config.cvae_chooser,
                )
                result.sampling = choice.summary()
                candidates = [(q, float("nan")) for q, _ in choice.starts]
                nelbos = [nelbo for _, nelbo in choice.starts]
            else:
                starts, report = sampler.sample(rng, config.starts)
                result.sampling = report.summary()
        except NoStartError as e:
            raise _StageError("choose", str(e)) from None
        if config.chooser != "cvae":
            candidates = _candidates(
                config, sampler.view, starts, observation, model, result
            )
        wall["choose"] = time.perf_counter() - t

        # 4. Reach the best start the planner can, in the known geometry.
        stage, t = "reach", time.perf_counter()
        checker = MakePandaCollisionChecker(
            scene=without_held_object(known), config=config.planner
        )
        reasons = []
        for i, candidate in enumerate(candidates):
            q, logit = candidate
            planned = plan(
                checker=checker,
                q_start=q_initial,
                q_goal=q,
                config=config.planner,
                rng=np.random.default_rng([seed, 0x9A7, i]),
            )
            if planned.success:
                break
            reasons.append(f"start {i}: {planned.failure_reason} ({planned.message})")
        else:
            raise _StageError(
                "reach", "the planner reached none of the starts: " + "; ".join(reasons)
            )
        result.q_start, result.logit, result.candidate = list(map(float, q)), logit, i
        if nelbos:
            result.nelbo = nelbos[i]
        result.score = float(1 / (1 + np.exp(-logit))) if np.isfinite(logit) else logit
        summary = planned.to_json()
        summary.pop("path")
        result.plan = summary
        wall["reach"] = time.perf_counter() - t

        # 5. One diagram: the reach, then the unchanged skill, judged on the truth.
        stage, t = "skill", time.perf_counter()
        runner = SkillEpisodeRunner(
            scene=scene,
            policy=policy,
            task=config.task,
            video=bool(video_path),
            q_build=q_initial,
            reach=True,
            # The model in the diagram scores the configuration the arm reached.
            scorer=None if model is None else AffordanceScorer(model),
            video_side="robot",
            meshcat=meshcat,
        )
        wall["build"] = time.perf_counter() - t
        t = time.perf_counter()
        timings: dict[str, float] = {}
        record = runner.run(
            spec=EpisodeSpec(task=config.task, index=0, seed=seed, split="test"),
            q0=np.asarray(q, float),
            object_source=scene.target.source,
            timings=timings,
            video_path=video_path,
            reach=planned.trajectory,
            observation=observation,
        )
        wall["skill"] = time.perf_counter() - t
        result.steps, result.sim_s = record.num_steps, timings["sim_s"]
        result.reached_score = timings.get("start_score", float("nan"))
        result.handover_s = float(planned.trajectory.end_time())
        result.success = bool(record.success and not record.collision)
        result.collision = bool(record.collision)
        result.failure_reason = record.failure_reason
        if record.collision and timings["sim_s"] <= result.handover_s + 1e-9:
            result.failure_reason += " (during the reach)"
            stage = "reach"
        result.stage = "" if result.success else stage
        result.video = str(video_path) if video_path else ""
    except _StageError as e:
        result.failure_reason, result.stage = e.reason, e.stage
        wall[e.stage] = time.perf_counter() - t
    return result


def run_bc2_episode(
    *,
    scene: sp.SceneSpec,
    config: PipelineConfig,
    seed: int,
    policy,
    bc2=None,
    video_path: str | None = None,
    meshcat=None,
) -> PipelineResult:
    """A BC2 baseline's episode (shared/paper/ §4.2): in one diagram, the BC2
    policy drives the arm from ``config.q_initial`` until its hand-over logit
    passes 0 (within ``config.bc2_max_steps``, else the failure "no hand-over"),
    then the unchanged skill runs from where the arm is (baselines/bc2_policy.py
    HandoverPolicy); the ContactMonitor judges the whole episode on the true
    geometry, as for every method. A failure before the hand-over is of stage
    "reach", after it of stage "skill". ``bc2``: the BC2 policy to use instead of
    the checkpoint the chooser names."""
    action = "ee" if config.chooser == "bc2-ee" else "joint"
    if bc2 is None:
        bc2 = _bc2(config.bc2_ee if action == "ee" else config.bc2_joint, action)
    wall: dict[str, float] = {}
    result = PipelineResult(success=False, collision=False, failure_reason="", stage="")
    result.wall_s = wall
    q_initial = np.asarray(config.q_initial, float)
    t = time.perf_counter()
    execution = ExecutionConfig(task=config.task)
    handover = HandoverPolicy(
        reach=bc2,
        skill=policy,
        max_reach_steps=config.bc2_max_steps,
        skill_max_steps=execution.max_steps,
    )
    runner = SkillEpisodeRunner(
        scene=scene,
        policy=handover,
        task=config.task,
        execution=dc.replace(execution, max_steps=handover.max_steps()),
        video=bool(video_path),
        q_build=q_initial,
        video_side="robot",
        meshcat=meshcat,
    )
    wall["build"] = time.perf_counter() - t
    t = time.perf_counter()
    timings: dict[str, float] = {}
    record = runner.run(
        spec=EpisodeSpec(task=config.task, index=0, seed=seed, split="test"),
        q0=q_initial,
        object_source=scene.target.source,
        timings=timings,
        video_path=video_path,
    )
    wall["skill"] = time.perf_counter() - t
    k = handover_step(runner.final_memory)
    log = runner.executor.log
    result.reach_steps, result.sim_s = k, timings["sim_s"]
    if 0 <= k < len(log):
        result.q_start = [float(v) for v in log[k].q]
        result.handover_s = float(log[k].t)
        result.steps = record.num_steps - k
    result.success = bool(record.success and not record.collision)
    result.collision = bool(record.collision)
    result.failure_reason = record.failure_reason
    before = k < 0 or timings["sim_s"] <= result.handover_s + 1e-9
    if record.collision and before:
        result.failure_reason += " (during the reach)"
    reach_failed = (record.collision and before) or record.failure_reason == NO_HANDOVER
    result.stage = "" if result.success else ("reach" if reach_failed else "skill")
    result.video = str(video_path) if video_path else ""
    return result
