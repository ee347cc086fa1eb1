"""Skill execution: twists from relative transforms, the executor in the station."""

import copy
import dataclasses as dc

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator

from w2s_drake.datasets.episode import relative_actions
from w2s_drake.perception.point_cloud import Cloud, SegmentedClouds
from w2s_drake.robot import panda
from w2s_drake.skills.skill_execution import (
    ExecutionConfig,
    SkillExecutor,
    _ExecState,
    step_towards,
    twist_from_relative,
)
from w2s_drake.station.outcome import (
    ContainerGeometry,
    grasp_failed,
    grasp_succeeded,
    placed_in_container,
)
from w2s_drake.station.station import MakeRobotDiagram


def test_twist_integrates_to_the_relative_transform():
    X_WE = RigidTransform(RollPitchYaw(0.3, -0.5, 1.0), [0.4, 0.1, 0.3])
    a = RigidTransform(RollPitchYaw(0.02, 0.01, -0.03), [0.004, -0.002, 0.003])
    dt = 1 / 30
    V = twist_from_relative(X_WE, a, dt)
    # Constant (w, v) in W for dt: the origin moves by v dt, the frame turns exp(w dt).
    w, v = V[:3] * dt, V[3:] * dt
    from pydrake.common.eigen_geometry import AngleAxis

    angle = np.linalg.norm(w)
    R = RotationMatrix(AngleAxis(angle, w / angle)) @ X_WE.rotation()
    X_next = RigidTransform(R, X_WE.translation() + v)
    np.testing.assert_allclose(
        X_next.GetAsMatrix4(), (X_WE @ a).GetAsMatrix4(), atol=1e-12
    )


def test_step_towards_is_bounded_and_reaches_the_goal():
    X_WE = RigidTransform([0.5, 0.0, 0.3])
    X_WG = RigidTransform(RollPitchYaw(0.0, 0.0, 0.5), [0.5, 0.1, 0.2])
    for _ in range(200):
        a = step_towards(X_WE, X_WG, max_translation=0.005, max_rotation=0.03)
        assert np.linalg.norm(a.translation()) <= 0.005 + 1e-12
        assert a.rotation().ToAngleAxis().angle() <= 0.03 + 1e-12
        X_WE = X_WE @ a
    np.testing.assert_allclose(X_WE.GetAsMatrix4(), X_WG.GetAsMatrix4(), atol=1e-9)


def test_relative_actions_recompose_the_trajectory():
    rng = np.random.default_rng(0)
    X = [
        RigidTransform(RollPitchYaw(*rng.normal(size=3)), rng.normal(size=3))
        for _ in range(5)
    ]
    M = np.array([x.GetAsMatrix4() for x in X])
    actions = relative_actions(M)
    for t in range(4):
        np.testing.assert_allclose(M[t] @ actions[t], M[t + 1], atol=1e-12)
    np.testing.assert_allclose(actions[-1], np.eye(4))


def test_success_rules():
    assert grasp_succeeded(np.array([0.16, 0.17]), 0.1)
    assert not grasp_succeeded(np.array([0.16, 0.14]), 0.1)
    assert not grasp_succeeded(np.array([]), 0.1)
    box = ContainerGeometry(inner_half_xy=(0.1, 0.08), rim_z=0.06, floor_z=0.01)
    assert placed_in_container(np.array([0.0, 0.0, 0.04]), 0.012, box, speed=0.0)[0]
    ok, why = placed_in_container(np.array([0.12, 0.0, 0.04]), 0.012, box, speed=0.0)
    assert not ok and "footprint" in why
    ok, why = placed_in_container(np.array([0.0, 0.0, 0.1]), 0.07, box, speed=0.0)
    assert not ok and "rim" in why
    ok, why = placed_in_container(np.array([0.0, 0.0, 0.04]), 0.012, box, speed=0.3)
    assert not ok and "moving" in why


def test_a_grasp_failed_early_never_succeeds_later():
    # grasp_failed on any prefix of the hold's heights implies that the whole hold
    # fails grasp_succeeded (the rule that stops a failed episode early), and a
    # hold that succeeds never failed on a prefix.
    rng = np.random.default_rng(0)
    for _ in range(2000):
        z = 0.1 + rng.uniform(0.02, 0.09, size=rng.integers(1, 12))
        for k in range(1, len(z) + 1):
            if grasp_failed(z[:k], 0.1):
                assert not grasp_succeeded(z, 0.1)
        if grasp_succeeded(z, 0.1):
            assert not any(grasp_failed(z[:k], 0.1) for k in range(1, len(z) + 1))
    assert not grasp_failed(np.array([]), 0.1)
    assert grasp_failed(np.array([0.16, 0.149]), 0.1)


def test_the_executor_state_copies_deeply_without_sharing_memory():
    state = _ExecState(
        phase="skill",
        phase_start=0.5,
        step=3,
        memory=[np.zeros(2)],
        end_reason="x",
        width_seen=0.04,
        blocked_at=1.5,
    )
    clone = copy.deepcopy(state)
    assert dc.astuple(dc.replace(clone, memory=None)) == dc.astuple(
        dc.replace(state, memory=None)
    )
    clone.memory[0][0] = 1.0
    assert state.memory[0][0] == 0.0  # the policy's memory is not shared


def test_bad_execution_config_is_rejected():
    with pytest.raises(ValueError, match="task"):
        ExecutionConfig(task="throw")
    with pytest.raises(ValueError, match="velocity_scale"):
        ExecutionConfig(velocity_scale=2.0)


class _GripAtOnce:
    """A policy that asks for the gripper at its first step."""

    def initial_memory(self):
        return None

    def act(self, obs, memory):
        return RigidTransform(), 1.0, memory


def _close(config: ExecutionConfig, measured) -> tuple[list[float], list[str]]:
    """The executor alone: the width commands and phases of 2.1 s of a grasp that
    grips at once, the measured width ``measured(command)`` fed back each step."""
    robot, model = MakeRobotDiagram(scene=None)
    executor = SkillExecutor(
        policy=_GripAtOnce(), plant=robot.plant(), model=model, config=config
    )
    context = executor.CreateDefaultContext()
    empty = Cloud(np.zeros((0, 3), np.float32), 0)
    executor.GetInputPort("panda_state").FixValue(
        context, np.r_[panda.Q_HOME, np.zeros(7)]
    )
    executor.GetInputPort("segmented_clouds").FixValue(
        context, SegmentedClouds(empty, empty, None, None)
    )
    width_port = executor.GetInputPort("gripper_width")
    executor.initialize(context, np.asarray(panda.Q_HOME))
    simulator = Simulator(executor, context)
    widths, phases = [], []
    for i in range(63):
        command = executor.GetOutputPort("gripper_width_desired").Eval(context)[0]
        width_port.FixValue(context, [measured(command)])
        simulator.AdvanceTo((i + 0.5) / config.rate_hz)
        widths.append(
            float(executor.GetOutputPort("gripper_width_desired").Eval(context)[0])
        )
        phases.append(executor.phase(context))
    return widths, phases


def test_a_close_ends_early_only_on_blocked_fingers():
    fixed = ExecutionConfig(task="grasp")
    early = ExecutionConfig(task="grasp", gripper_stop_speed=0.01)
    # Fingers stopped by a 4 cm object once the command passes it.
    widths, phases = _close(early, lambda command: max(command, 0.04))
    blocked = next(i for i, w in enumerate(widths) if w == 0.0)
    # Blocked two steps after contact (0.8 s); the command jumps to the grip.
    assert 0.8 < blocked / early.rate_hz < 0.95
    assert phases.index("post") - blocked == round(early.gripper_settle_s * 30)
    # The same close with the fixed phase: 1.8 s, the command ramping to 0.
    widths, phases = _close(fixed, lambda command: max(command, 0.04))
    assert phases.index("post") == round(fixed.gripper_s * 30)
    assert widths[30] > 0.02
    # Free fingers (a missed grasp) follow the command: never blocked.
    widths, phases = _close(early, lambda command: command)
    assert phases.index("post") == round(early.gripper_s * 30)
    with pytest.raises(ValueError, match="gripper_stop_speed"):
        ExecutionConfig(gripper_stop_speed=-1.0)
