"""``run_pipeline_episode``: one deployed episode, observe, know, choose, reach,
skill, one step per stage (the story: w2s_drake/pipeline/__init__.py); the policy
baselines' episodes it hands over to are in policy_episode.py."""

import dataclasses as dc
import re
import time
from pathlib import Path

import numpy as np

from w2s_drake.affordance.scorer import AffordanceScorer
from w2s_drake.baselines.cvae_chooser import choose_cvae_starts
from w2s_drake.optimisation.start_configuration import (
    SolveStartConfiguration,
    best_starts,
)
from w2s_drake.oracles.oracle_start import HeldInHand
from w2s_drake.oracles.place_scene_check import place_oracle_start
from w2s_drake.pipeline.episode_diagram import (
    _affordance,
    _cvae,
    _skill,
    run_episode_diagram,
)
from w2s_drake.pipeline.pipeline_config import (
    BC2_CHOOSERS,
    E2E_CHOOSERS,
    PLACE_CHOOSERS,
    PipelineConfig,
    PipelineResult,
)
from w2s_drake.pipeline.policy_episode import run_bc2_episode, run_e2e_episode
from w2s_drake.planning.collision_checker import HandAttachment
from w2s_drake.planning.planner import MakePandaCollisionChecker, plan
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.kinematic_view import KinematicView, without_held_object
from w2s_drake.skills.perceived_scene import PerceivedScene
from w2s_drake.skills.scene_observation import (
    SceneObservation,
    TargetNotVisibleError,
    observe_scene,
)
from w2s_drake.skills.start_sampler import NoStartError, StartDomain, StartSampler


def _candidates(config, view, sampler_starts, observation, model, result):
    """The starts to try, best first: (q, logit) pairs."""
    if config.chooser == "naive":
        return [(s.q, float("nan")) for s in sampler_starts[: config.starts]]
    encoding = model.encode(observation.target_W, observation.obstacles_W)
    initial = [s.q for s in sampler_starts]
    if len(initial) > config.starts:  # more draws: the best ``starts`` by score
        initial = best_starts(model, encoding, np.stack(initial), config.starts)
    solved = SolveStartConfiguration(
        view=view,
        model=model,
        encoding=encoding,
        initial=initial,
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
    known: sp.SceneSpec,
    q_initial: np.ndarray,
    planner: PlannerConfig,
    held: HandAttachment | None = None,
) -> sp.SceneSpec:
    """The perceived scene without the voxel boxes that the arm at its initial
    configuration already occupies (with ``held``: the held object in its hand
    too): a cell is up to one voxel larger than what was seen, so near the hand it
    can reach into the robot, which is certainly free space there (and the station
    refuses a scene that starts interpenetrating)."""
    checker = MakePandaCollisionChecker(
        scene=known if held is not None else without_held_object(known),
        config=dc.replace(planner, clearance=1e-3),
        attached=held,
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
    scene: sp.SceneSpec,
    observation: SceneObservation,
    config: PipelineConfig,
    held: HandAttachment | None = None,
) -> sp.SceneSpec:
    """What the robot plans against: the scene's own meshes with
    ``config.privileged_geometry``, else the perceived scene (the observation's
    clouds as voxel boxes, those the arm, holding ``held`` when placing, occupies
    at ``config.q_initial`` dropped)."""
    if config.privileged_geometry:
        return scene
    known = PerceivedScene(
        scene=scene,
        target_W=observation.target_W,
        obstacles_W=observation.obstacles_W,
        config=config.perceived,
    )
    return _clear_of_robot(
        known, np.asarray(config.q_initial, float), config.planner, held
    )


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
    e2e=None,
    held: HeldInHand | None = None,
) -> PipelineResult:
    """Runs one deployed episode in ``scene`` (see the module docstring).

    Args:
        scene: the true scene (its target is the object to grasp, or the object
            held when placing, wherever the scene puts it).
        config: the pipeline's settings (default PipelineConfig()).
        seed: seeds the observation's noise, the sampler, the planner and the
            episode's sensor noise.
        video_path: film the episode (reach and skill) to this MP4.
        meshcat: a pydrake Meshcat to draw the episode (reach and skill) in; the
            recording is published there for replay when it ends.
        model, policy, cvae, bc2, e2e: an AffordanceModel, skill policy,
            CVAEModel, BC2 policy and end-to-end policy to use instead of the
            checkpoints the config names (tests, evaluation workers).
        held: place: the held object in the hand and its grasp (OracleStart.held,
            e.g. from scenario_place_scene); None: the place oracle's scene check
            finds it (place_oracle_start, deterministic in the scene). The object
            is in the hand from the start of the episode on: observed with, carried
            through the reach (robot geometry in the sampler's, the optimiser's
            and the planner's collision checks) and placed by the skill.
    """
    config = (config or PipelineConfig()).with_shipped_paths()
    if scene.task != config.task:
        raise ValueError(f"the scene is for {scene.task}, the pipeline {config.task}")
    scene.require_target("the pipeline")
    if config.task == "place":
        if config.chooser not in PLACE_CHOOSERS:
            raise ValueError(
                f"chooser {config.chooser!r}: the place pipeline runs the naive and "
                "affordance choosers only (the baselines are grasp checkpoints)"
            )
    else:
        held = None
    wall: dict[str, float] = {}
    result = PipelineResult(success=False, collision=False, failure_reason="", stage="")
    result.wall_s = wall
    rng = np.random.default_rng([seed, 0x9199])
    if config.chooser in E2E_CHOOSERS:
        return run_e2e_episode(
            scene=scene,
            config=config,
            seed=seed,
            e2e=e2e,
            video_path=video_path,
            meshcat=meshcat,
        )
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
    if model is not None and model.task not in (None, config.task):
        raise ValueError(
            f"the affordance model is for {model.task}, the pipeline {config.task}"
        )
    if config.task == "place" and held is None:
        start = place_oracle_start(scene)
        if not start:
            raise ValueError(
                "the place oracle's check does not complete this scene "
                f"({start.verdict.reason}): no held grasp to deploy with"
            )
        held = start.held
    attached = (
        None
        if held is None
        else HandAttachment(name=scene.target.name, X_EO=held.X_EO, width=held.width)
    )
    if config.chooser == "cvae" and cvae is None:
        cvae = _cvae(config.cvae)
    domain = StartDomain.load(Path(config.skill))
    q_initial = np.asarray(config.q_initial, float)
    stage = "observe"
    try:
        # 1. Observe the true scene with the wrist camera.
        t = time.perf_counter()
        true_view = KinematicView(
            scene=scene, margin_m=config.sampler.margin_m, held=attached
        )
        try:
            observation = observe_scene(true_view, seed=seed, config=config.observation)
        except TargetNotVisibleError as e:
            raise _StageError("observe", str(e)) from None
        result.observed_target_points = observation.target_raw_count
        wall["observe"] = time.perf_counter() - t

        # 2. The geometry the robot plans against.
        stage, t = "know", time.perf_counter()
        known = known_scene(scene, observation, config, attached)
        if not config.privileged_geometry:
            result.perceived_boxes = len(known.structure)
        sampler = StartSampler(
            scene=known, domain=domain, config=config.sampler, held=attached
        )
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
                draws = (
                    config.starts
                    if config.chooser == "naive"
                    else config.start_draws or config.starts
                )
                starts, report = sampler.sample(rng, draws)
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
        # Place: the held object is robot geometry during the reach.
        checker = MakePandaCollisionChecker(
            scene=known if attached is not None else without_held_object(known),
            config=config.planner,
            attached=attached,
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
        record, _, timings = run_episode_diagram(
            scene=scene,
            policy=policy,
            task=config.task,
            seed=seed,
            q_initial=q_initial,
            q0=q,
            wall=wall,
            reach=planned.trajectory,
            observation=observation,
            # The model in the diagram scores the configuration the arm reached.
            scorer=None if model is None else AffordanceScorer(model),
            video_path=video_path,
            meshcat=meshcat,
            held=held,
        )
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
