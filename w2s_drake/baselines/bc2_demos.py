"""BC2 demonstrations: the planner's path from the scene's initial configuration to
one of its rollouts' successful starts, executed in the station at 30 Hz.

``run_bc2_demo_episode(spec)`` is the episode function of a BC2 demonstration run
(datasets/demo_run.py with ``rollouts``; ``w2s demos --task bc2``). Its spec's
``source`` names the rollout dataset, scene and rollout; the episode

1. reads the scene (the rollout record's scene YAML) and the start q*;
2. plans from the initial configuration (the pipeline's, Q_HOME) to q* with the
   planner against the scene's own geometry (the expert is privileged, as the
   oracles are), timed within the skill execution's joint velocity limits so the
   executor follows it without clipping;
3. runs a PlanFollower (baselines/bc2_policy.py) through the SkillExecutor in the
   station, as the skills run: every step logs the wrist camera's segmented target
   cloud in E_t, X_WE, the commanded end-effector pose delta a_t = X_EtEt+1 and q;
   at the hand-over step (the path's end plus a few steps of holding still) the
   episode ends;
4. labels the hand-over on the last step (the gripper label's place: 1 there, 0
   elsewhere, the action there the identity) and keeps the demonstration if the
   reach touched nothing (the ContactMonitor, as in every episode) and ended at q*
   (every joint within ``REACHED_RAD``).

The record's actions are the end-effector deltas BC2-EE learns; BC2-joint learns
the joint deltas of its q (bc_dataset.joint_deltas). A failed plan, a collision or
a start not reached is a failed attempt with its reason.
"""

import dataclasses as dc
import time

import numpy as np

from w2s_drake.baselines.bc2_policy import HANDOVER, HandoverPolicy, PlanFollower
from w2s_drake.datasets.demo_run import parse_rollout_source
from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.datasets.rollout_dataset import RolloutDataset
from w2s_drake.planning.planner import MakePandaCollisionChecker, plan
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.scene_file import scene_from_yaml
from w2s_drake.skills.kinematic_view import without_held_object
from w2s_drake.skills.skill_episode import SkillEpisodeRunner
from w2s_drake.skills.skill_execution import ExecutionConfig

# A demonstration must end this close to its start in every joint, rad.
REACHED_RAD = 0.02
# Steps of holding still at the path's end before the hand-over (0.1 s).
SETTLE_STEPS = 3
# The longest reach demonstrated, steps at 30 Hz (the BC2 policy's limit too).
MAX_REACH_STEPS = 300


def demo_planner_config(execution: ExecutionConfig) -> PlannerConfig:
    """The planner's settings for demonstrations: its timing within the joint
    velocity limits the skill execution applies."""
    # 0.9: Toppra's timing meets its limits only to its tolerance.
    return PlannerConfig(velocity_scale=0.9 * execution.velocity_scale)


def failed_record(spec, scene_yaml, source, reason, timings, collision=False):
    """A failed attempt's record: no steps, the reason."""
    empty = np.zeros((0, 4, 4))
    return EpisodeRecord(
        spec=spec,
        scene_yaml=scene_yaml,
        object_source=source,
        success=False,
        collision=collision,
        failure_reason=reason,
        target_cloud_E=np.zeros((0, 0, 3), np.float32),
        target_raw_count=np.zeros(0, np.int32),
        X_WE=empty,
        actions=empty.copy(),
        gripper=np.zeros(0, np.uint8),
        q=np.zeros((0, 7)),
        timings=timings,
    )


def plan_reach(
    *,
    scene: sp.SceneSpec,
    q_from: np.ndarray,
    q_to: np.ndarray,
    planner: PlannerConfig,
    seed: int,
    timings: dict[str, float],
) -> tuple[PlanFollower | None, str]:
    """The demonstrated reach: the planner's path from ``q_from`` to ``q_to``
    against the scene's own geometry (``timings["plan_s"]``), as a PlanFollower
    that holds its end for SETTLE_STEPS; (None, why) if there is no plan or it
    is longer than MAX_REACH_STEPS."""
    t = time.perf_counter()
    checker = MakePandaCollisionChecker(
        scene=without_held_object(scene), config=planner
    )
    planned = plan(
        checker=checker,
        q_start=np.asarray(q_from, float),
        q_goal=np.asarray(q_to, float),
        config=planner,
        rng=np.random.default_rng([seed, 0xBC2]),
    )
    timings["plan_s"] = time.perf_counter() - t
    if not planned.success:
        return None, f"no plan: {planned.failure_reason} ({planned.message})"
    follower = PlanFollower(planned.trajectory, settle_steps=SETTLE_STEPS)
    if follower.handover_step >= MAX_REACH_STEPS:
        steps = follower.handover_step
        return None, f"path too long: {steps} steps (limit {MAX_REACH_STEPS})"
    return follower, ""


def record_bc2_demo(
    *,
    spec: EpisodeSpec,
    scene: sp.SceneSpec,
    q_start: np.ndarray,
    object_source: str,
    q_initial: np.ndarray = panda.Q_HOME,
    planner: PlannerConfig | None = None,
) -> EpisodeRecord:
    """One BC2 demonstration in ``scene`` from ``q_initial`` to ``q_start`` (see
    the module docstring); seeded by ``spec.seed`` (planner and sensor noise)."""
    timings: dict[str, float] = {}
    execution = ExecutionConfig(task=scene.task)
    planner = planner or demo_planner_config(execution)
    scene_yaml = sp.scene_to_yaml(scene)
    follower, why = plan_reach(
        scene=scene,
        q_from=q_initial,
        q_to=q_start,
        planner=planner,
        seed=spec.seed,
        timings=timings,
    )
    if follower is None:
        return failed_record(spec, scene_yaml, object_source, why, timings)
    policy = HandoverPolicy(reach=follower, max_reach_steps=MAX_REACH_STEPS)
    runner = SkillEpisodeRunner(
        scene=scene,
        policy=policy,
        task=scene.task,
        execution=dc.replace(execution, max_steps=policy.max_steps()),
        q_build=np.asarray(q_initial, float),
        judge=(lambda *_: (True, "")) if scene.task == "place" else None,
    )
    record = runner.run(
        spec=spec,
        q0=np.asarray(q_initial, float),
        object_source=object_source,
        timings=timings,
    )
    if record.collision:
        return dc.replace(record, success=False)
    if record.failure_reason != HANDOVER:
        return dc.replace(record, success=False)
    error = float(np.max(np.abs(record.q[-1] - np.asarray(q_start, float))))
    if error > REACHED_RAD:
        reason = f"start not reached: {error:.3f} rad off in a joint"
        return dc.replace(record, success=False, failure_reason=reason)
    gripper = np.zeros(record.num_steps, np.uint8)
    gripper[-1] = 1
    actions = record.actions.copy()
    actions[-1] = np.eye(4)
    return dc.replace(
        record, success=True, failure_reason="", gripper=gripper, actions=actions
    )


def run_bc2_demo_episode(spec: EpisodeSpec) -> EpisodeRecord:
    """A BC2 demonstration run's episode function: the start its ``source`` names
    (datasets/demo_run.rollout_source)."""
    root, scene_index, rollout = parse_rollout_source(spec.source)
    record = RolloutDataset(root).load(scene_index)
    if not (record.success[rollout] and not record.looking_away[rollout]):
        raise ValueError(f"{spec.source}: not a successful start")
    return record_bc2_demo(
        spec=spec,
        scene=scene_from_yaml(record.scene_yaml),
        q_start=record.q[rollout],
        object_source=record.object_source,
    )
