"""SkillEpisodeRunner: one scene built once, each start a fresh episode, identical to
an episode built on its own."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from w2s_drake.datasets.episode import EpisodeSpec
from w2s_drake.evaluation.station_demo import StationDemoConfig, demo_scene
from w2s_drake.oracles.waypoint_oracle import (
    OracleConfig,
    WaypointOracle,
    grasp_waypoints,
)
from w2s_drake.robot import panda
from w2s_drake.robot.inverse_kinematics import solve_tcp_ik
from w2s_drake.skills.skill_episode import SkillEpisodeRunner, execute_skill_episode
from w2s_drake.station.station import MakeRobotDiagram


@pytest.fixture(scope="module")
def box_grasp():
    """The demo box, a top-down grasp of it, and two starts above it."""
    scene = demo_scene(StationDemoConfig(box_yaw_deg=0.0))
    p_WO = scene.target.X_WO.GetDeterministicValue().translation()
    R_WG = RotationMatrix(np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1.0]]))
    X_WG = RigidTransform(R_WG, p_WO + [0, 0, 0.03])
    robot, model = MakeRobotDiagram(scene=scene, static_objects=True)
    starts = [
        solve_tcp_ik(
            robot=robot,
            model=model,
            X_WTcp=RigidTransform(R_WG, p_WO + offset),
            q_seed=panda.Q_HOME,
        )
        for offset in ([0.0, 0.0, 0.25], [0.05, -0.05, 0.2])
    ]
    policy = WaypointOracle(grasp_waypoints(X_WG, 0.08), OracleConfig())
    return scene, policy, starts


def test_a_runner_resets_every_start_and_matches_a_fresh_build(box_grasp):
    scene, policy, (q_a, q_b) = box_grasp
    spec = EpisodeSpec(task="grasp", index=0, seed=5)
    fresh = execute_skill_episode(
        spec=spec, scene=scene, q0=q_a, policy=policy, object_source="box", timings={}
    )
    runner = SkillEpisodeRunner(scene=scene, policy=policy, task="grasp")
    other = runner.run(spec=spec, q0=q_b, object_source="box")
    again = runner.run(spec=spec, q0=q_a, object_source="box")
    assert fresh.success and other.success and again.success
    np.testing.assert_allclose(other.q[0], q_b, atol=1e-9)
    # The second start in the same runner is the episode built on its own.
    np.testing.assert_array_equal(again.X_WE, fresh.X_WE)
    np.testing.assert_array_equal(again.target_cloud_E, fresh.target_cloud_E)
    assert again.timings["build_s"] == runner.build_s


def test_a_place_runner_needs_a_judge(box_grasp):
    scene, policy, _ = box_grasp
    with pytest.raises(ValueError, match="needs a judge"):
        SkillEpisodeRunner(scene=scene, policy=policy, task="place")


def test_a_reach_runs_before_the_skill_and_must_end_at_its_start(box_grasp):
    from pydrake.geometry import Meshcat
    from pydrake.trajectories import PiecewisePolynomial

    scene, policy, (q_a, q_b) = box_grasp
    spec = EpisodeSpec(task="grasp", index=0, seed=5)
    meshcat = Meshcat()
    runner = SkillEpisodeRunner(
        scene=scene, policy=policy, task="grasp", reach=True, meshcat=meshcat
    )
    assert not meshcat.HasPath("/drake/visualizer")
    reach = PiecewisePolynomial.CubicShapePreserving(
        [0.0, 1.5], np.column_stack([q_b, q_a]), zero_end_point_derivatives=True
    )
    record = runner.run(spec=spec, q0=q_a, object_source="box", reach=reach)
    assert record.success, record.failure_reason
    # The skill's first step comes after the hand-over, from (about) its start.
    assert runner.executor.log[0].t >= 1.5 - 1e-9
    np.testing.assert_allclose(record.q[0], q_a, atol=5e-3)
    # The episode (the station's bodies, the Panda's too) was drawn in Meshcat.
    assert meshcat.HasPath("/drake/visualizer")
    assert any(meshcat.HasPath(f"/drake/visualizer/{p}") for p in ("panda", "station"))
    with pytest.raises(ValueError, match="not at the skill's start"):
        runner.run(spec=spec, q0=q_b, object_source="box", reach=reach)
    plain = SkillEpisodeRunner(scene=scene, policy=policy, task="grasp")
    with pytest.raises(ValueError, match="reach=True"):
        plain.run(spec=spec, q0=q_a, object_source="box", reach=reach)


@pytest.mark.slow
def test_a_failed_grasp_stops_early_with_the_verdict_of_the_whole_episode(box_grasp):
    scene, _, (q_a, _) = box_grasp
    # The oracle closes the hand 12 cm above the box: the lift holds nothing.
    p_WO = scene.target.X_WO.GetDeterministicValue().translation()
    R_WG = RotationMatrix(np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1.0]]))
    miss = WaypointOracle(
        grasp_waypoints(RigidTransform(R_WG, p_WO + [0, 0, 0.15]), 0.08),
        OracleConfig(),
    )
    spec = EpisodeSpec(task="grasp", index=0, seed=5)
    records = [
        SkillEpisodeRunner(
            scene=scene, policy=miss, task="grasp", stop_at_failure=stop
        ).run(spec=spec, q0=q_a, object_source="box")
        for stop in (True, False)
    ]
    stopped, whole = records
    assert (
        not whole.success and whole.failure_reason == "object not held after the lift"
    )
    assert (stopped.success, stopped.failure_reason) == (False, whole.failure_reason)
    np.testing.assert_array_equal(stopped.q, whole.q)  # the same skill steps
    # Stopped at the hold's first height, not a second later.
    assert stopped.timings["sim_s"] < whole.timings["sim_s"] - 0.8
