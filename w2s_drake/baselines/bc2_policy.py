"""The BC2 baselines' policies (shared/paper/ §4.2): one behaviour-cloned policy
brings the arm from its initial configuration to a start and signals the hand-over,
then the unchanged skill runs.

Both are SkillPolicies (skills/skill_execution.py), run by one SkillExecutor at
30 Hz, so the reach and the skill see the same wrist-camera observations and are
judged by the same ContactMonitor:

- ``PlanFollower``: the expert of the BC2 demonstrations. It follows a timed
  planner path q(t) in joint space (a_t = q((k+1) dt) - q(k dt)), holds still for
  ``settle_steps`` at its end, then signals the hand-over (logit +inf).
- ``HandoverPolicy``: a reach policy (a PlanFollower, or a BC2 checkpoint as a
  BCSkillPolicy: end-effector pose deltas for BC2-EE, joint deltas for BC2-joint)
  until its hand-over logit passes the threshold, then the skill from a fresh
  memory, its steps counted from the hand-over. Its gripper logit is the skill's
  only: the reach never closes the gripper. It ends the episode itself
  (``finished``): "no hand-over" when the reach has not signalled within
  ``max_reach_steps``, "handover" at the hand-over when it has no skill (recording
  demonstrations), "timeout" when the skill runs past its own step limit.
"""

import dataclasses as dc
from typing import Any

import numpy as np
from pydrake.trajectories import Trajectory

from w2s_drake.skills.skill_execution import Observation

HANDOVER = "handover"
NO_HANDOVER = "no hand-over"


class PlanFollower:
    """Follows a timed joint trajectory (7 rows, rad, from t = 0) at ``rate_hz``.

    Its memory is the step count; step k's action is the joint delta
    q((k+1) dt) - q(k dt) (the trajectory clamped at its end). From step
    ceil(T / dt) + settle_steps on it signals the hand-over.
    """

    def __init__(
        self, trajectory: Trajectory, *, rate_hz: float = 30.0, settle_steps: int = 3
    ):
        if trajectory.rows() != 7 or trajectory.cols() != 1:
            raise ValueError(
                f"PlanFollower: need a 7x1 trajectory, got {trajectory.rows()}x"
                f"{trajectory.cols()}"
            )
        self._trajectory = trajectory
        self._dt = 1.0 / rate_hz
        end = trajectory.end_time()
        self.handover_step = int(np.ceil(end / self._dt - 1e-9)) + int(settle_steps)

    def _q(self, step: int) -> np.ndarray:
        t = min(step * self._dt, self._trajectory.end_time())
        return self._trajectory.value(t).ravel()

    def initial_memory(self) -> int:
        return 0

    def act(self, obs: Observation, memory: int) -> tuple[np.ndarray, float, int]:
        """(joint delta (7,), hand-over logit, next step)."""
        k = int(memory)
        logit = np.inf if k >= self.handover_step else -np.inf
        return self._q(k + 1) - self._q(k), logit, k + 1


@dc.dataclass
class HandoverMemory:
    """A HandoverPolicy's memory: which stage runs, each policy's memory, and
    when the hand-over happened (-1: not yet) and why the episode ends ("")."""

    reach_memory: Any
    skill_memory: Any = None
    handover_step: int = -1
    end: str = ""


class HandoverPolicy:
    """A reach policy, then (at its hand-over signal) the skill.

    Args:
        reach: a SkillPolicy whose logit signals the hand-over.
        skill: the skill run from the hand-over (None: end the episode there).
        max_reach_steps: the reach gives up after this many steps ("no hand-over").
        skill_max_steps: the skill's own step limit ("timeout").
        threshold: a reach logit above this hands over (the executor's default).
    """

    def __init__(
        self,
        *,
        reach,
        skill=None,
        max_reach_steps: int = 300,
        skill_max_steps: int = 240,
        threshold: float = 0.0,
    ):
        if max_reach_steps < 1 or skill_max_steps < 1:
            raise ValueError(
                f"HandoverPolicy: step limits must be >= 1, got {max_reach_steps}, "
                f"{skill_max_steps}"
            )
        self.reach, self.skill = reach, skill
        self.task = getattr(skill, "task", None)
        self.max_reach_steps = int(max_reach_steps)
        self.skill_max_steps = int(skill_max_steps)
        self.threshold = float(threshold)

    def max_steps(self) -> int:
        """The executor's step limit that lets both stages run to theirs."""
        return self.max_reach_steps + self.skill_max_steps + 1

    def initial_memory(self) -> HandoverMemory:
        return HandoverMemory(reach_memory=self.reach.initial_memory())

    def finished(self, memory: HandoverMemory) -> str:
        """Why the episode ends after this step ("" while it goes on)."""
        return memory.end

    def act(self, obs: Observation, memory: HandoverMemory):
        m = dc.replace(memory)
        if m.handover_step < 0:
            a, logit, m.reach_memory = self.reach.act(obs, m.reach_memory)
            if logit <= self.threshold:
                if obs.step + 1 >= self.max_reach_steps:
                    m.end = NO_HANDOVER
                return a, -np.inf, m
            m.handover_step = obs.step
            if self.skill is None:
                m.end = HANDOVER
                return a, -np.inf, m
            m.skill_memory = self.skill.initial_memory()
        step = obs.step - m.handover_step
        a, logit, m.skill_memory = self.skill.act(
            dc.replace(obs, step=step), m.skill_memory
        )
        if step + 1 >= self.skill_max_steps and logit <= self.threshold:
            m.end = "timeout"
        return a, logit, m


def handover_step(memory: Any) -> int:
    """The step of a HandoverPolicy's memory at which the skill took over (-1:
    never, or not a HandoverPolicy's memory)."""
    return memory.handover_step if isinstance(memory, HandoverMemory) else -1
