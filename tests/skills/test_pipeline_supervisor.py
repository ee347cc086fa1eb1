"""PipelineSupervisor alone: the reach's commands until it ends, the skill's after."""

import numpy as np
import pytest
from pydrake.trajectories import PiecewisePolynomial

from w2s_drake.skills.pipeline_supervisor import HoldTrajectory, PipelineSupervisor

Q0 = np.zeros(7)
Q1 = np.linspace(0.1, 0.7, 7)


def context_at(system, t, reach):
    context = system.CreateDefaultContext()
    handover = system.set_reach(context, reach)
    system.GetInputPort("skill_q_desired").FixValue(context, np.full(7, 9.0))
    system.GetInputPort("skill_v_desired").FixValue(context, np.full(7, -9.0))
    system.GetInputPort("skill_width_desired").FixValue(context, [0.02])
    context.SetTime(t)
    return context, handover


def out(system, context, port):
    return system.GetOutputPort(port).Eval(context)


def test_it_follows_the_reach_then_passes_the_skill_through():
    system = PipelineSupervisor(reach_width=0.08)
    reach = PiecewisePolynomial.FirstOrderHold([0.0, 2.0], np.column_stack([Q0, Q1]))
    mid, handover = context_at(system, 1.0, reach)
    assert handover == pytest.approx(2.0)
    np.testing.assert_allclose(out(system, mid, "panda_q_desired"), Q1 / 2)
    np.testing.assert_allclose(out(system, mid, "panda_v_desired"), Q1 / 2)
    np.testing.assert_allclose(out(system, mid, "gripper_width_desired"), [0.08])
    assert system.stage(mid) == "reach" and out(system, mid, "stage")[0] == 0
    after, _ = context_at(system, 2.0, reach)
    np.testing.assert_allclose(out(system, after, "panda_q_desired"), 9.0)
    np.testing.assert_allclose(out(system, after, "panda_v_desired"), -9.0)
    np.testing.assert_allclose(out(system, after, "gripper_width_desired"), [0.02])
    assert system.stage(after) == "skill" and out(system, after, "stage")[0] == 1


def test_a_hold_hands_over_at_once_and_bad_reaches_are_refused():
    system = PipelineSupervisor(reach_width=0.08)
    context, handover = context_at(system, 0.0, HoldTrajectory(Q1))
    assert handover < 1e-5
    np.testing.assert_allclose(out(system, context, "panda_q_desired"), Q1)
    with pytest.raises(ValueError, match="7x1"):
        system.set_reach(
            context, PiecewisePolynomial.FirstOrderHold([0, 1], np.zeros((6, 2)))
        )
    late = PiecewisePolynomial.FirstOrderHold([1.0, 2.0], np.column_stack([Q0, Q1]))
    with pytest.raises(ValueError, match="t = 0"):
        system.set_reach(context, late)


def test_the_start_score_is_read_once_at_the_handover():
    from pydrake.systems.analysis import Simulator

    system = PipelineSupervisor(reach_width=0.08)
    reach = PiecewisePolynomial.FirstOrderHold([0.0, 0.5], np.column_stack([Q0, Q1]))
    context, _ = context_at(system, 0.0, reach)
    score = system.GetInputPort("start_score").FixValue(context, [0.25])
    simulator = Simulator(system, context)
    simulator.AdvanceTo(0.4)
    assert np.isnan(system.start_score(context))
    simulator.AdvanceTo(0.6)
    assert system.start_score(context) == pytest.approx(0.25)
    score.GetMutableData().set_value(np.array([0.9]))  # later scores are not kept
    simulator.AdvanceTo(1.0)
    assert system.start_score(context) == pytest.approx(0.25)
