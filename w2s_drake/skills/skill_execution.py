"""Skill execution, shared by the oracles, the learnt skills and the baselines.

A skill policy sees the segmented target cloud in its end-effector frame E_t and the
pose X_WE_t, and returns the relative transform to the next frame,
a_t = X_WE_t^-1 X_WE_t+1, and a gripper logit. The executor applies a_t as the
end-effector spatial velocity that reaches X_WE_t a_t in one period (1/30 s),
through differential inverse kinematics (Drake's DoDifferentialInverseKinematics, with
the Panda's joint position and velocity limits) on the commanded joint positions.
When the gripper logit says so, the skill ends: the gripper closes (grasp) or opens
(place), then the arm lifts (grasp) or retreats (place) 10 cm and holds still, and
the episode is over.

A policy may instead act in joint space (the BC2-joint baseline, the planner's path
followed as a demonstration): its a_t is then a (7,) array of joint deltas, rad,
added to the commanded joint positions within the same velocity and position limits.
A policy with a ``finished(memory) -> str`` method ends the episode when it returns
a reason (e.g. "handover", "no hand-over"; baselines/bc2_policy.py).
"""

import copy
import dataclasses as dc
from typing import Any, Protocol

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.value import Value
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DifferentialInverseKinematicsStatus,
    DoDifferentialInverseKinematics,
)
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import EventStatus, LeafSystem

from w2s_drake.datasets.episode import TASKS
from w2s_drake.perception.point_cloud import SegmentedClouds
from w2s_drake.robot import panda

PHASES = ("wait", "skill", "gripper", "post", "hold", "done")
# How far (m) the width command must be ahead of the measured width for stopped
# fingers to count as blocked: the ramp gains gripper_speed / rate_hz (1.7 mm at
# 5 cm/s and 30 Hz) a step on blocked fingers, so 3 mm is two steps after contact,
# and above the PD's lag in free motion (kd / kp x speed, under 1 mm).
GRIP_LAG = 3e-3


@dc.dataclass
class Observation:
    """What a skill policy sees at one step."""

    # (N, 3) float32 target cloud in E_t; (0, 3) when nothing was seen.
    target_cloud_E: np.ndarray
    # Target pixels seen before resampling.
    target_raw_count: int
    # Pose of the end-effector (TCP) frame in the world.
    X_WE: RigidTransform
    # Steps since the skill started.
    step: int


class SkillPolicy(Protocol):
    """A closed-loop skill. Its memory (e.g. an LSTM state) is passed in and out, so
    it lives in the executor's Context and a new context starts a fresh episode.
    """

    def initial_memory(self) -> Any:
        """Memory at the start of an episode."""

    def act(self, obs: Observation, memory: Any) -> tuple[RigidTransform, float, Any]:
        """Returns (a_t = X_EtEt+1, gripper logit, next memory); a_t may instead be
        a (7,) array of joint deltas, rad (a joint-space policy)."""


@dc.dataclass
class ExecutionConfig:
    """Timing and limits of skill execution."""

    task: str = "grasp"
    # Seconds to let the scene settle (e.g. a held object in the hand) before the skill.
    settle_s: float = 0.0
    # Skill rate, Hz.
    rate_hz: float = 30.0
    # A gripper logit above this ends the skill (0 is probability 1/2).
    gripper_logit_threshold: float = 0.0
    # The skill gives up after this many steps.
    max_steps: int = 240
    # Seconds given to the gripper to close / open before the arm moves on, and the
    # speed of the opening command, m/s.
    # A gentle 5 cm/s closing lets the pads centre the object instead of knocking it.
    gripper_s: float = 1.8
    gripper_speed: float = 0.05
    # > 0: the close ends early once the fingers are blocked (an object between
    # them): the measured width moves slower than this (m/s) while the command is
    # GRIP_LAG ahead of it. The command then jumps to its goal (the force limit's
    # grip, which the ramp would reach later) and the phase ends gripper_settle_s
    # after; 0 keeps the fixed gripper_s (docs/affordance.md, "Rollout speed").
    gripper_stop_speed: float = 0.0
    gripper_settle_s: float = 0.2
    # Lift (grasp) or retreat (place) distance along world +z, m, and its duration, s.
    post_distance: float = 0.10
    post_s: float = 1.0
    # Holding still after the lift / retreat, s (the success window).
    hold_s: float = 1.0
    # Fraction of the Panda's joint velocity limits diff IK may use.
    velocity_scale: float = 0.5
    # Gripper opening while the skill runs (grasp) and after release (place), m.
    open_width: float = 2 * panda.FINGER_MAX

    def __post_init__(self):
        if self.task not in TASKS:
            raise ValueError(f"ExecutionConfig.task {self.task!r} not in {TASKS}")
        if self.rate_hz <= 0 or self.max_steps <= 0:
            raise ValueError(f"rate_hz and max_steps must be positive: {self}")
        if self.gripper_stop_speed < 0 or self.gripper_settle_s < 0:
            raise ValueError(
                "gripper_stop_speed and gripper_settle_s must be >= 0: "
                f"{self.gripper_stop_speed}, {self.gripper_settle_s}"
            )
        if not 0 < self.velocity_scale <= 1:
            raise ValueError(
                f"velocity_scale must be in (0, 1], got {self.velocity_scale}"
            )

    def duration_after_skill(self) -> float:
        """Seconds from the gripper action to the end of the episode."""
        return self.gripper_s + self.post_s + self.hold_s


@dc.dataclass
class StepRecord:
    """One skill step, as logged for datasets and evaluation."""

    t: float
    target_cloud_E: np.ndarray
    target_raw_count: int
    X_WE: np.ndarray  # 4x4
    # 4x4, a_t (of a joint-space action: the commanded X_EtEt+1 it makes).
    action: np.ndarray
    gripper: int
    q: np.ndarray  # 7


@dc.dataclass
class _ExecState:
    phase: str = "wait"
    phase_start: float = 0.0
    step: int = 0
    memory: Any = None
    # "" while running; why the skill ended otherwise ("gripper", "timeout", ...).
    end_reason: str = ""
    # The gripper phase's previous measured width (m; nan before its first step)
    # and when the fingers were found blocked (s; nan: not yet).
    width_seen: float = float("nan")
    blocked_at: float = float("nan")

    def __deepcopy__(self, memo):
        # Drake clones abstract state by deepcopy at every update (30 Hz); the
        # generic dataclass path took 7 % of a rollout's CPU time (profiled). The
        # fields are immutable but the policy's memory, which is deep-copied.
        return _ExecState(
            phase=self.phase,
            phase_start=self.phase_start,
            step=self.step,
            memory=copy.deepcopy(self.memory, memo),
            end_reason=self.end_reason,
            width_seen=self.width_seen,
            blocked_at=self.blocked_at,
        )


def twist_from_relative(
    X_WE: RigidTransform, a: RigidTransform, dt: float
) -> np.ndarray:
    """Spatial velocity V_WE (w, v in W) that moves E to X_WE a in dt seconds.

    Drake's spatial velocity is that of E's origin, so the origin moves on the straight
    line R_WE p_a while the frame turns by R_a: no SE(3) log coupling is needed.
    """
    R_WE = X_WE.rotation().matrix()
    w_E = a.rotation().ToAngleAxis()
    w = R_WE @ (w_E.axis() * w_E.angle())
    v = R_WE @ a.translation()
    return np.concatenate([w, v]) / dt


class TcpDiffIk:
    """Kinematics of the Panda's TCP and one differential-IK step (Drake's
    DoDifferentialInverseKinematics within the joint position and velocity limits).

    Holds a scratch plant context for the Jacobian (workspace, not state).
    """

    def __init__(
        self, *, plant, model: panda.PandaModel, dt: float, velocity_scale: float
    ):
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._tcp = plant.GetFrameByName(model.tcp_frame, model.instance)
        self._arm = panda.arm_joint_indices(plant, model.instance)
        self.dt = dt
        self._params = DifferentialInverseKinematicsParameters(7, 7)
        self._params.set_time_step(dt)
        self._params.set_joint_position_limits((panda.Q_LOWER, panda.Q_UPPER))
        v_max = velocity_scale * panda.V_MAX
        self._params.set_joint_velocity_limits((-v_max, v_max))

    def _set_q(self, q: np.ndarray) -> None:
        q_full = self._plant.GetPositions(self._context)
        q_full[self._arm] = q
        self._plant.SetPositions(self._context, q_full)

    def tcp_pose(self, q: np.ndarray) -> RigidTransform:
        """X_WE for arm joints q."""
        self._set_q(q)
        return self._tcp.CalcPoseInWorld(self._context)

    def velocities(self, q: np.ndarray, v: np.ndarray, V_WE: np.ndarray) -> np.ndarray:
        """Joint velocities that best realise the TCP spatial velocity V_WE from q."""
        self._set_q(q)
        W = self._plant.world_frame()
        J = self._plant.CalcJacobianSpatialVelocity(
            self._context, JacobianWrtVariable.kV, self._tcp, np.zeros(3), W, W
        )[:, self._arm]
        result = DoDifferentialInverseKinematics(q, v, V_WE, J, self._params)
        if result.status == DifferentialInverseKinematicsStatus.kNoSolutionFound:
            return np.zeros(7)
        return result.joint_velocities

    def joint_velocities(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Joint velocities that move q by the joint deltas dq (rad) in one step,
        within the velocity limits and without leaving the position limits."""
        dq = np.asarray(dq, float).reshape(7)
        v_max = self._params.get_joint_velocity_limits()[1]
        v = np.clip(dq / self.dt, -v_max, v_max)
        q_next = np.clip(q + self.dt * v, panda.Q_LOWER, panda.Q_UPPER)
        return (q_next - q) / self.dt


def kinematic_dry_run(
    *,
    diff_ik: TcpDiffIk,
    policy: SkillPolicy,
    q0: np.ndarray,
    max_steps: int,
    path: list | None = None,
) -> tuple[bool, np.ndarray]:
    """Runs a policy that ignores the clouds (an oracle) with perfect joint tracking
    and no physics; (reached its gripper action, final q). Tens of milliseconds: used
    to pick oracle goals the arm can reach from q0 without running into a limit.
    With ``path``, every step's q is appended to it."""
    q, v = np.asarray(q0, float).copy(), np.zeros(7)
    memory = policy.initial_memory()
    empty = np.zeros((0, 3), np.float32)
    for step in range(max_steps):
        if path is not None:
            path.append(q.copy())
        X_WE = diff_ik.tcp_pose(q)
        a, logit, memory = policy.act(Observation(empty, 0, X_WE, step), memory)
        if logit > 0:
            return True, q
        v = diff_ik.velocities(q, v, twist_from_relative(X_WE, a, diff_ik.dt))
        q = q + diff_ik.dt * v
    return False, q


class SkillExecutor(LeafSystem):
    """Runs a SkillPolicy at ``rate_hz`` and drives the station's command ports.

    .. pydrake_system::

        name: SkillExecutor
        input_ports:
        - panda_state
        - segmented_clouds
        - gripper_width
        output_ports:
        - panda_q_desired
        - panda_v_desired
        - gripper_width_desired

    The commanded joint positions (discrete state) start at the measured ones when
    the context is initialised (``initialize``). Each step is appended to ``log`` (a
    sink, like a logger; ``initialize`` clears it).
    """

    def __init__(
        self,
        *,
        policy: SkillPolicy,
        plant,
        model: panda.PandaModel,
        config: ExecutionConfig,
        initial_width: float | None = None,
    ):
        super().__init__()
        self._policy = policy
        self._config = config
        self._dt = 1.0 / config.rate_hz
        # Kinematics and diff IK on a Panda-only plant.
        self._ik = TcpDiffIk(
            plant=plant, model=model, dt=self._dt, velocity_scale=config.velocity_scale
        )
        self._skill_width = (
            config.open_width
            if initial_width is None
            else float(np.clip(initial_width, 0.0, 2 * panda.FINGER_MAX))
        )
        self.log: list[StepRecord] = []

        self._state_port = self.DeclareVectorInputPort("panda_state", 14)
        # The measured finger opening, m: read only by a close that ends when the
        # fingers are blocked (ExecutionConfig.gripper_stop_speed).
        self._width_port = self.DeclareVectorInputPort("gripper_width", 1)
        self._clouds_port = self.DeclareAbstractInputPort(
            "segmented_clouds", Value(SegmentedClouds(*[None] * 4))
        )
        # The commands are three discrete state groups, each its own output port:
        # state output ports are evaluated in C++, so the plant's every step
        # (2 ms) calls no Python (profiled: 4 % of a rollout's CPU time before).
        self._q_cmd = self.DeclareDiscreteState(panda.Q_HOME)
        self._v_cmd = self.DeclareDiscreteState(np.zeros(7))
        self._width_cmd = self.DeclareDiscreteState(np.zeros(1))
        self._exec = self.DeclareAbstractState(Value(_ExecState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._dt, 0.0, self._update)
        self.DeclareStateOutputPort("panda_q_desired", self._q_cmd)
        self.DeclareStateOutputPort("panda_v_desired", self._v_cmd)
        self.DeclareStateOutputPort("gripper_width_desired", self._width_cmd)

    # --- context set-up -------------------------------------------------------------
    def initialize(
        self, context, q0: np.ndarray, *, start_time: float | None = None
    ) -> None:
        """Starts a fresh episode in this system's ``context`` from joint angles q0.

        The skill waits until ``start_time`` (default: the context's time) plus the
        config's ``settle_s``, holding q0: in the pipeline, the reach to q0 ends at
        ``start_time`` and the supervisor hands the station over then."""
        context.get_mutable_discrete_state(self._q_cmd).SetFromVector(q0)
        context.get_mutable_discrete_state(self._v_cmd).SetFromVector(np.zeros(7))
        context.get_mutable_discrete_state(self._width_cmd).SetFromVector(
            [self._skill_width]
        )
        t0 = context.get_time() if start_time is None else float(start_time)
        context.get_mutable_abstract_state(self._exec).set_value(
            _ExecState(memory=self._policy.initial_memory(), phase_start=t0)
        )
        self.log = []

    def phase(self, context) -> str:
        return context.get_abstract_state(self._exec).get_value().phase

    def end_reason(self, context) -> str:
        return context.get_abstract_state(self._exec).get_value().end_reason

    def memory(self, context) -> Any:
        """The policy's memory after the latest step (e.g. where a two-stage
        policy handed over)."""
        return context.get_abstract_state(self._exec).get_value().memory

    def tcp_pose(self, q: np.ndarray) -> RigidTransform:
        """X_WE for arm joints q."""
        return self._ik.tcp_pose(q)

    # --- the periodic step ------------------------------------------------------------
    def _update(self, context, state) -> EventStatus:
        config = self._config
        t = context.get_time()
        exe = dc.replace(context.get_abstract_state(self._exec).get_value())
        q_cmd = context.get_discrete_state(self._q_cmd).value().copy()
        v_cmd = context.get_discrete_state(self._v_cmd).value().copy()
        width = float(context.get_discrete_state(self._width_cmd).value()[0])
        v_next = np.zeros(7)
        if exe.phase == "wait" and t - exe.phase_start >= config.settle_s - 1e-9:
            exe.phase = "skill"
        if exe.phase == "skill":
            q_meas = self._state_port.Eval(context)[:7]
            X_WE = self.tcp_pose(q_meas)
            clouds = self._clouds_port.Eval(context)
            obs = Observation(
                target_cloud_E=clouds.target_E.points,
                target_raw_count=clouds.target_E.raw_count,
                X_WE=X_WE,
                step=exe.step,
            )
            a, logit, exe.memory = self._policy.act(obs, exe.memory)
            grip = int(logit > config.gripper_logit_threshold)
            finished = getattr(self._policy, "finished", None)
            why = finished(exe.memory) if finished is not None else ""
            if grip or why:
                action = np.eye(4)
            elif isinstance(a, RigidTransform):
                V_WE = twist_from_relative(X_WE, a, self._dt)
                v_next = self._ik.velocities(q_cmd, v_cmd, V_WE)
                action = a.GetAsMatrix4()
            else:
                v_next = self._ik.joint_velocities(q_cmd, a)
                X_cmd = self.tcp_pose(q_cmd)
                X_next = self.tcp_pose(q_cmd + self._dt * v_next)
                action = (X_cmd.inverse() @ X_next).GetAsMatrix4()
            self.log.append(
                StepRecord(
                    t=t,
                    target_cloud_E=obs.target_cloud_E,
                    target_raw_count=obs.target_raw_count,
                    X_WE=X_WE.GetAsMatrix4(),
                    action=action,
                    gripper=grip,
                    q=q_meas.copy(),
                )
            )
            exe.step += 1
            if grip:
                exe.phase, exe.phase_start, exe.end_reason = "gripper", t, "gripper"
            elif why:
                exe.phase, exe.end_reason = "done", why
            elif exe.step >= config.max_steps:
                exe.phase, exe.end_reason = "done", "timeout"
                v_next = np.zeros(7)
        elif exe.phase == "gripper":
            # The fingers move at a bounded speed, as a real hand's do.
            goal = 0.0 if config.task == "grasp" else config.open_width
            step = config.gripper_speed * self._dt
            width = float(np.clip(goal, width - step, width + step))
            if config.gripper_stop_speed > 0:
                width = self._close_until_blocked(context, exe, width, goal)
            if t - exe.phase_start >= config.gripper_s - 1e-9 or (
                t - exe.blocked_at >= config.gripper_settle_s - 1e-9
            ):
                exe.phase, exe.phase_start = "post", t
        elif exe.phase == "post":
            if t - exe.phase_start >= config.post_s - 1e-9:
                exe.phase, exe.phase_start = "hold", t
            else:
                up = config.post_distance / config.post_s
                v_next = self._ik.velocities(q_cmd, v_cmd, np.r_[0, 0, 0, 0, 0, up])
        elif exe.phase == "hold":
            if t - exe.phase_start >= config.hold_s - 1e-9:
                exe.phase = "done"
        q_next = q_cmd + self._dt * v_next
        state.get_mutable_discrete_state(self._q_cmd).SetFromVector(q_next)
        state.get_mutable_discrete_state(self._v_cmd).SetFromVector(v_next)
        state.get_mutable_discrete_state(self._width_cmd).SetFromVector([width])
        state.get_mutable_abstract_state(self._exec).set_value(exe)
        return EventStatus.Succeeded()

    def _close_until_blocked(
        self, context, exe: _ExecState, width: float, goal: float
    ) -> float:
        """The width command of a close that ends when the fingers are blocked
        (ExecutionConfig.gripper_stop_speed); updates exe's blocked time."""
        if not np.isnan(exe.blocked_at):
            return goal
        seen = float(self._width_port.Eval(context)[0])
        speed = abs(seen - exe.width_seen) / self._dt
        exe.width_seen = seen
        if speed < self._config.gripper_stop_speed and abs(width - seen) > GRIP_LAG:
            exe.blocked_at = context.get_time()
            return goal
        return width


def relative_transform(X_WA: RigidTransform, X_WB: RigidTransform) -> RigidTransform:
    """X_AB."""
    return X_WA.inverse() @ X_WB


def step_towards(
    X_WE: RigidTransform,
    X_WG: RigidTransform,
    *,
    max_translation: float,
    max_rotation: float,
) -> RigidTransform:
    """a = X_EE' moving E towards G by at most the given step (m, rad), in E."""
    X_EG = X_WE.inverse() @ X_WG
    p = X_EG.translation()
    angle_axis = X_EG.rotation().ToAngleAxis()
    dist, angle = float(np.linalg.norm(p)), float(angle_axis.angle())
    scale = min(
        1.0,
        max_translation / dist if dist > 0 else 1.0,
        max_rotation / angle if angle > 0 else 1.0,
    )
    R = RotationMatrix(AngleAxis(angle * scale, angle_axis.axis()))
    return RigidTransform(R, p * scale)
