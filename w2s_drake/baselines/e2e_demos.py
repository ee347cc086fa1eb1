"""End-to-end demonstrations (shared/paper/ supplementary §4.1): in an
oracle-validated cluttered scene, the planner's path from the episode's initial
configuration to the oracle's start, then the oracle's grasp, one continuous
episode executed in the station at 30 Hz.

``run_e2e_demo_episode(spec)`` is the episode function of an end-to-end
demonstration run (datasets/demo_run.py with ``env_types``; ``w2s demos --task
e2e-grasp``). Its spec's ``source`` names the env type (demo_run.scene_source);
the episode

1. generates a scene of that env type from ``spec.seed`` and ``spec.split``, kept
   only where the grasp oracle completes the task in it (scenes.generator with
   the oracle check, as the rollouts and the evaluation make theirs), and keeps
   what the check chose: the grasp and the oracle's start q0
   (oracles.grasp_episode.grasp_oracle_start);
2. plans from the initial configuration (the pipeline's, Q_HOME) to q0 against
   the scene's own geometry (the expert is privileged, as the oracles are), timed
   within the skill execution's joint velocity limits (bc2_demos.plan_reach);
3. runs, through one SkillExecutor in the station, a HandoverPolicy
   (bc2_policy.py): the PlanFollower along that path, holding its end for a few
   steps, then the scripted oracle from wherever the arm is, to the gripper's
   close, the lift and the hold; every step logs what the skills log: the wrist
   camera's segmented target cloud in E_t, X_WE, the commanded end-effector delta
   a_t = X_EtEt+1 (of the reach's joint deltas too) and q;
4. keeps the demonstration where the grasp succeeded as DESIGN §5 judges it and
   the ContactMonitor saw no collision, reach included.

The gripper label is the oracle's: 1 at the step the gripper closes (the last),
0 elsewhere. BC-EE learns the recorded a_t, BC-joint the joint deltas of its q
(bc_dataset.joint_deltas). A scene that cannot be generated, a failed plan, a
collision or a dropped object is a failed attempt with its reason.
"""

import dataclasses as dc
import time

import numpy as np

from w2s_drake.baselines.bc2_demos import (
    MAX_REACH_STEPS,
    demo_planner_config,
    failed_record,
    plan_reach,
)
from w2s_drake.baselines.bc2_policy import HandoverPolicy, handover_step
from w2s_drake.datasets.demo_run import parse_scene_source
from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.fileio import one_line
from w2s_drake.oracles.grasp_episode import grasp_oracle_start
from w2s_drake.oracles.oracle_start import OracleStart
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.generator import GenerationError, GeneratorConfig, generate_scene
from w2s_drake.skills.skill_episode import SkillEpisodeRunner
from w2s_drake.skills.skill_execution import ExecutionConfig


def record_e2e_demo(
    *,
    spec: EpisodeSpec,
    scene: sp.SceneSpec,
    start: OracleStart,
    q_initial: np.ndarray = panda.Q_HOME,
    planner: PlannerConfig | None = None,
    timings: dict[str, float] | None = None,
) -> EpisodeRecord:
    """One end-to-end demonstration in ``scene`` from ``q_initial``: the planner to
    the oracle's start ``start.q0``, then the oracle (see the module docstring);
    seeded by ``spec.seed`` (planner and sensor noise)."""
    if not start:
        raise ValueError(f"the oracle did not complete the task: {start.verdict}")
    if scene.task != "grasp":
        raise ValueError("end-to-end demonstrations are of grasp scenes so far")
    timings = {} if timings is None else timings
    execution = ExecutionConfig(task=scene.task)
    planner = planner or demo_planner_config(execution)
    source = start.object_source
    follower, why = plan_reach(
        scene=scene,
        q_from=q_initial,
        q_to=start.q0,
        planner=planner,
        seed=spec.seed,
        timings=timings,
    )
    if follower is None:
        return failed_record(spec, sp.scene_to_yaml(scene), source, why, timings)
    policy = HandoverPolicy(
        reach=follower,
        skill=start.oracle(),
        max_reach_steps=MAX_REACH_STEPS,
        skill_max_steps=execution.max_steps,
    )
    runner = SkillEpisodeRunner(
        scene=scene,
        policy=policy,
        task=scene.task,
        execution=dc.replace(execution, max_steps=policy.max_steps()),
        q_build=np.asarray(q_initial, float),
    )
    record = runner.run(
        spec=spec,
        q0=np.asarray(q_initial, float),
        object_source=source,
        timings=timings,
    )
    reason = record.failure_reason
    if record.collision and handover_step(runner.final_memory) < 0:
        reason += " (during the reach)"
    success = bool(record.success and not record.collision)
    return dc.replace(record, success=success, failure_reason="" if success else reason)


def run_e2e_demo_episode(spec: EpisodeSpec) -> EpisodeRecord:
    """An end-to-end demonstration run's episode function: a scene of the env
    type its ``source`` names (datasets/demo_run.scene_source), generated from its
    seed and validated by the oracle, then record_e2e_demo there."""
    env_type = parse_scene_source(spec.source)
    if spec.task != "grasp":
        raise ValueError(
            "end-to-end demonstrations of place wait for the place pipeline "
            "(issue 21); only grasp is recorded so far"
        )
    timings: dict[str, float] = {}
    found: list[OracleStart] = []

    def grasp_oracle_completes(scene: sp.SceneSpec):
        # The generator's oracle check, keeping what it chose (grasp and start).
        found.append(grasp_oracle_start(scene))
        return found[-1].verdict

    t = time.perf_counter()
    try:
        scene = generate_scene(
            env_type=env_type,
            seed=spec.seed,
            task=spec.task,
            config=GeneratorConfig(split=spec.split),
            oracle=grasp_oracle_completes,
        )
    except GenerationError as e:
        reason = f"no scene: {one_line(str(e))}"
        return failed_record(spec, "", "", reason, timings)
    timings["generate_s"] = time.perf_counter() - t
    return record_e2e_demo(spec=spec, scene=scene, start=found[-1], timings=timings)
