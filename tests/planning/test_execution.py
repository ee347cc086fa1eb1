import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from w2s_drake.planning.execution import (
    AddPlanCommand,
    MakePlanSource,
    check_executed_motion,
)
from w2s_drake.planning.time_parameterisation import TimeSegments
from w2s_drake.robot.panda import Q_HOME


def test_plan_source_outputs_q_and_v():
    path = np.array([Q_HOME, Q_HOME + 0.3])
    timed = TimeSegments(path)
    source = MakePlanSource(trajectory=timed.trajectory)
    context = source.CreateDefaultContext()
    t = 0.4 * timed.duration
    context.SetTime(t)
    out = source.get_output_port().Eval(context)
    assert out.shape == (14,)
    np.testing.assert_allclose(out[:7], timed.trajectory.value(t).ravel(), atol=1e-9)
    np.testing.assert_allclose(
        out[7:], timed.trajectory.EvalDerivative(t, 1).ravel(), atol=1e-9
    )
    # After the end: hold the goal, zero velocity.
    context.SetTime(timed.duration + 1.0)
    out = source.get_output_port().Eval(context)
    np.testing.assert_allclose(out[:7], path[-1], atol=1e-6)
    np.testing.assert_allclose(out[7:], 0.0)


def test_plan_source_rejects_wrong_rows():
    from pydrake.trajectories import PiecewisePolynomial

    with pytest.raises(ValueError, match="7x1"):
        MakePlanSource(trajectory=PiecewisePolynomial(np.zeros((3, 1))))


def test_add_plan_command_in_a_diagram():
    timed = TimeSegments(np.array([Q_HOME, Q_HOME - 0.2]))
    builder = DiagramBuilder()
    q_port, v_port = AddPlanCommand(builder=builder, trajectory=timed.trajectory)
    assert q_port.size() == 7 and v_port.size() == 7
    log = builder.AddSystem(VectorLogSink(7))
    builder.Connect(q_port, log.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(timed.duration)
    data = log.FindLog(simulator.get_context()).data()
    np.testing.assert_allclose(data[:, -1], Q_HOME - 0.2, atol=1e-6)


def test_executed_motion_check(wall_checker, q_left, q_right):
    # A "logged" motion straight through the wall, 5 samples: the gaps are filled
    # at the checker's resolution, so the collision is found and timed.
    s = np.linspace(0.0, 1.0, 5)
    Q = q_left + s[:, None] * (q_right - q_left)
    times = np.linspace(0.0, 2.0, 5)
    check = check_executed_motion(checker=wall_checker, q_samples=Q, times=times)
    assert not check.collision_free
    assert 0.0 < check.first_collision_time < 1.0 + 1e-9
    assert any("wall" in other for _, other, _ in check.colliding_pairs)
    # A free motion; (N, 14) states are accepted.
    q_goal = q_left + np.array([0.4, -0.2, 0.0, 0.3, 0.0, 0.0, 0.5])
    Q = q_left + s[:, None] * (q_goal - q_left)
    states = np.hstack([Q, np.zeros_like(Q)])
    check = check_executed_motion(checker=wall_checker, q_samples=states)
    assert check.collision_free and check.num_checked > len(Q)
    with pytest.raises(ValueError, match="N, 7"):
        check_executed_motion(checker=wall_checker, q_samples=np.zeros((5, 3)))
