import numpy as np
import pytest

from w2s_drake.planning.collision_checker import _bisection_order
from w2s_drake.planning.planner import MakePandaCollisionChecker
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.robot.panda import Q_HOME


def test_edge_step_follows_from_geometry(wall_checker):
    bounds = wall_checker.bounds
    # Every arm joint carries geometry; inboard joints reach further.
    assert np.all(bounds.joint_reach > 0.1)
    assert bounds.joint_reach[0] >= bounds.joint_reach[-1]
    # The Panda reaches ~1 m from joint 1: the chain bound must cover that.
    assert bounds.joint_reach[0] > 1.0
    config = wall_checker.config
    r = bounds.min_radius
    expected = min(
        config.min_obstacle_thickness + 2 * (r + config.clearance),
        4 * r + 2 * config.self_clearance,
    )
    assert wall_checker.max_displacement == pytest.approx(expected)
    assert wall_checker.edge_step == pytest.approx(expected / bounds.reach_norm)


def test_full_q_writes_arm_and_holds_fingers(wall_checker, q_left):
    # The planning plant has the scene welded: 7 arm + 2 finger positions.
    q = wall_checker.full_q(Q_HOME)
    assert q.shape == (9,)
    arm = wall_checker._arm
    np.testing.assert_array_equal(q[arm], Q_HOME)
    fingers = np.setdiff1d(np.arange(9), arm)
    np.testing.assert_allclose(q[fingers], wall_checker.config.finger_width / 2)
    batch = wall_checker.full_q(np.stack([Q_HOME, q_left]))
    assert batch.shape == (2, 9)
    np.testing.assert_array_equal(batch[1, arm], q_left)


def test_configs_and_pairs(wall_checker, q_left, q_right):
    assert wall_checker.check_config(Q_HOME)
    assert wall_checker.check_config(q_left) and wall_checker.check_config(q_right)
    q_in_wall = 0.5 * (q_left + q_right)  # Joint 1 at 0: the hand inside the wall.
    free = wall_checker.check_configs(np.stack([Q_HOME, q_in_wall]))
    assert free.tolist() == [True, False]
    pairs = wall_checker.colliding_pairs(q_in_wall)
    assert pairs and all(d < wall_checker.config.clearance for _, _, d in pairs)
    assert any("wall" in other for _, other, _ in pairs)


def test_thin_board_is_not_stepped_over(wall_scene, q_left, q_right):
    # A 1 cm board (the thinnest obstacle the default step guarantees) between two
    # free configurations, no clearance: a coarse sampling misses nothing here only
    # because of the edge step.
    config = PlannerConfig(clearance=0.0)
    checker = MakePandaCollisionChecker(
        scene=wall_scene(thickness=0.01, height=0.3), config=config
    )
    assert checker.check_config(q_left) and checker.check_config(q_right)
    assert not checker.check_edge(q_left, q_right)
    assert not checker.check_edge(q_right, q_left, ends_free=True)
    alpha = checker.measure_edge(q_left, q_right)
    assert 0.0 < alpha < 0.5  # The board is at joint 1 = 0, half way.
    assert not checker.check_edges(q_left[None], q_right[None])[0]
    # Every robot point moves at most max_displacement between checked samples.
    n = np.ceil(checker.displacement_bound(q_right - q_left) / checker.max_displacement)
    assert n > 10


def test_bisection_order_covers_every_sample_once():
    for n in (1, 2, 3, 7, 8, 100):
        s = _bisection_order(n)
        assert s[0] == 0.0 and s[1] == 1.0
        np.testing.assert_allclose(np.sort(s), np.arange(n + 1) / n)
    # Coarse first: the middle comes right after the ends.
    assert _bisection_order(8)[2] == 0.5


def test_tcp_jacobian_matches_finite_differences(wall_checker):
    X, J = wall_checker.tcp_pose_and_jacobian(Q_HOME)
    assert J.shape == (6, 7)
    dq = np.zeros(7)
    dq[1] = 1e-6
    X2, _ = wall_checker.tcp_pose_and_jacobian(Q_HOME + dq)
    v = (X2.translation() - X.translation()) / 1e-6
    np.testing.assert_allclose(v, J[3:, 1], atol=1e-4)


def test_configurations_checked_are_counted(wall_checker, q_left):
    q_goal = q_left + np.array([0.4, -0.2, 0.0, 0.3, 0.0, 0.0, 0.5])  # A free edge.
    n = int(
        np.ceil(
            wall_checker.displacement_bound(q_goal - q_left)
            / wall_checker.max_displacement
        )
    )
    wall_checker.reset_counters()
    assert wall_checker.check_edge(q_left, q_goal)
    assert wall_checker.configurations_checked == n + 1  # Ends and interior.
    wall_checker.reset_counters()
    assert wall_checker.check_edge(q_left, q_goal, ends_free=True)
    assert wall_checker.configurations_checked == n - 1
    wall_checker.reset_counters()
    assert wall_checker.measure_edge(q_left, q_goal) == 1.0
    assert n - 1 <= wall_checker.configurations_checked - 1 <= n + 1
    assert (wall_checker.config_checks, wall_checker.edge_checks) == (0, 1)
