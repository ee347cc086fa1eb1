"""The episodes of the baselines whose learnt policy replaces the pipeline's
observe, choose and reach (shared/paper/ supplementary §4.1-4.2): one diagram from
the initial configuration, the same as every method's (episode_diagram.py), the
ContactMonitor judging the whole episode on the true geometry (DESIGN §5).

- ``run_bc2_episode`` (choosers ``bc2-ee``, ``bc2-joint``): the BC2 policy reaches
  a start and signals the hand-over, then the unchanged skill runs;
- ``run_e2e_episode`` (choosers ``bc-ee``, ``bc-joint``): the end-to-end policy
  runs the whole episode, reach and grasp, in clutter.
"""

import dataclasses as dc

import numpy as np

from w2s_drake.baselines.bc2_policy import NO_HANDOVER, HandoverPolicy, handover_step
from w2s_drake.pipeline.episode_diagram import _learnt_policy, run_episode_diagram
from w2s_drake.pipeline.pipeline_config import (
    POLICY_CHECKPOINTS,
    PipelineConfig,
    PipelineResult,
)
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.skill_execution import ExecutionConfig


def _learnt(config: PipelineConfig):
    """The checkpoint the policy chooser names, loaded and checked."""
    field, role, action = POLICY_CHECKPOINTS[config.chooser]
    return _learnt_policy(getattr(config, field), role, action)


def _outcome(result: PipelineResult, record) -> None:
    result.success = bool(record.success and not record.collision)
    result.collision = bool(record.collision)
    result.failure_reason = record.failure_reason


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
    then the unchanged skill ``policy`` runs from where the arm is
    (baselines/bc2_policy.py HandoverPolicy). A failure before the hand-over is of
    stage "reach", after it of stage "skill". ``bc2``: the BC2 policy to use
    instead of the checkpoint the chooser names."""
    wall: dict[str, float] = {}
    result = PipelineResult(success=False, collision=False, failure_reason="", stage="")
    result.wall_s = wall
    q_initial = np.asarray(config.q_initial, float)
    execution = ExecutionConfig(task=config.task)
    handover = HandoverPolicy(
        reach=bc2 if bc2 is not None else _learnt(config),
        skill=policy,
        max_reach_steps=config.bc2_max_steps,
        skill_max_steps=execution.max_steps,
    )
    record, runner, timings = run_episode_diagram(
        scene=scene,
        policy=handover,
        task=config.task,
        seed=seed,
        q_initial=q_initial,
        q0=q_initial,
        wall=wall,
        execution=dc.replace(execution, max_steps=handover.max_steps()),
        video_path=video_path,
        meshcat=meshcat,
    )
    k = handover_step(runner.final_memory)
    log = runner.executor.log
    result.reach_steps, result.sim_s = k, timings["sim_s"]
    if 0 <= k < len(log):
        result.q_start = [float(v) for v in log[k].q]
        result.handover_s = float(log[k].t)
        result.steps = record.num_steps - k
    _outcome(result, record)
    before = k < 0 or timings["sim_s"] <= result.handover_s + 1e-9
    if record.collision and before:
        result.failure_reason += " (during the reach)"
    reach_failed = (record.collision and before) or record.failure_reason == NO_HANDOVER
    result.stage = "" if result.success else ("reach" if reach_failed else "skill")
    result.video = str(video_path) if video_path else ""
    return result


def run_e2e_episode(
    *,
    scene: sp.SceneSpec,
    config: PipelineConfig,
    seed: int,
    e2e=None,
    video_path: str | None = None,
    meshcat=None,
) -> PipelineResult:
    """An end-to-end baseline's episode (shared/paper/ supplementary §4.1): one
    learnt policy controls the whole episode from ``config.q_initial``, moving the
    arm (end-effector pose deltas for bc-ee, joint deltas for bc-joint) until its
    gripper logit passes 0, within ``config.e2e_max_steps`` (else "timeout"); then
    the grasp is judged as every method's. There is no observation, start, planner
    or skill: every failure is of stage "skill", the one stage that runs (a
    collision anywhere is a collision in the skill). ``e2e``: the policy to use
    instead of the checkpoint the chooser names."""
    wall: dict[str, float] = {}
    result = PipelineResult(success=False, collision=False, failure_reason="", stage="")
    result.wall_s = wall
    q_initial = np.asarray(config.q_initial, float)
    execution = dc.replace(
        ExecutionConfig(task=config.task), max_steps=config.e2e_max_steps
    )
    record, _, timings = run_episode_diagram(
        scene=scene,
        policy=e2e if e2e is not None else _learnt(config),
        task=config.task,
        seed=seed,
        q_initial=q_initial,
        q0=q_initial,
        wall=wall,
        execution=execution,
        video_path=video_path,
        meshcat=meshcat,
    )
    result.steps, result.sim_s = record.num_steps, timings["sim_s"]
    _outcome(result, record)
    result.stage = "" if result.success else "skill"
    result.video = str(video_path) if video_path else ""
    return result
