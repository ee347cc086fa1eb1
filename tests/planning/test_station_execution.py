"""The plan drives the station's arm; the executed motion stays collision free."""

import math

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from w2s_drake.planning.execution import AddPlanCommand, check_executed_motion
from w2s_drake.planning.planner import MakePandaCollisionChecker, plan
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.robot.panda import FINGER_MAX
from w2s_drake.station.station import MakeStation, StationConfig


def test_station_follows_the_plan_around_the_wall(wall_scene, q_left, q_right):
    scene = wall_scene()
    # An iteration budget, no wall clock: the plan does not depend on the load.
    config = PlannerConfig(time_limit=math.inf, max_iterations=2000)
    checker = MakePandaCollisionChecker(scene=scene, config=config)
    result = plan(
        checker=checker,
        q_start=q_left,
        q_goal=q_right,
        config=config,
        rng=np.random.default_rng(0),
    )
    assert result.success and len(result.path) > 2

    station = MakeStation(scene=scene, config=StationConfig(q0=list(q_left)))
    builder = DiagramBuilder()
    builder.AddSystem(station.diagram)
    q_desired, v_desired = AddPlanCommand(builder=builder, trajectory=result.trajectory)
    builder.Connect(q_desired, station.diagram.GetInputPort("panda_q_desired"))
    builder.Connect(v_desired, station.diagram.GetInputPort("panda_v_desired"))
    gripper = builder.AddSystem(ConstantVectorSource([2 * FINGER_MAX]))
    builder.Connect(
        gripper.get_output_port(), station.diagram.GetInputPort("gripper_width_desired")
    )
    logger = LogVectorOutput(station.diagram.GetOutputPort("panda_state"), builder)
    diagram = builder.Build()

    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    station.set_default_state(context)
    simulator.AdvanceTo(result.duration + 0.5)

    log = logger.FindLog(context)
    states = log.data().T
    # Tracked to the goal, and never in collision on the way (no clearance: real
    # contact is what counts here; the plan itself kept 1 cm).
    np.testing.assert_allclose(states[-1, :7], q_right, atol=0.02)
    t = np.minimum(log.sample_times(), result.trajectory.end_time())
    commanded = result.trajectory.vector_values(t).T
    tracking_error = np.abs(states[:, :7] - commanded).max()
    assert tracking_error < 0.1, tracking_error
    contact_checker = MakePandaCollisionChecker(
        scene=scene, config=PlannerConfig(clearance=0.0)
    )
    check = check_executed_motion(
        checker=contact_checker, q_samples=states, times=log.sample_times()
    )
    assert check.collision_free, check.colliding_pairs
