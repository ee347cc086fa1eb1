import math

import numpy as np
import pytest

from w2s_drake.planning.planner import (
    MakePandaCollisionChecker,
    MalformedQueryError,
    plan,
)
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.planning.reaching_queries import MakeBenchmarkScene, SolvePregraspIk
from w2s_drake.planning.shortcutting import path_length
from w2s_drake.robot.panda import Q_HOME, Q_LOWER, Q_UPPER

# The tests' budget: RRT-Connect iterations and no wall clock (time_limit=inf),
# so that a loaded machine can neither fail a query nor change its path (the wall
# query needs ~21 iterations).
BUDGET = dict(time_limit=math.inf, max_iterations=500)


def _plan(checker, q_start, q_goal, seed=0, **config):
    return plan(
        checker=checker,
        q_start=q_start,
        q_goal=q_goal,
        config=PlannerConfig(**{**BUDGET, **config}),
        rng=np.random.default_rng(seed),
        timed=False,
    )


def _assert_free_path(checker, result, q_start, q_goal):
    assert result.success, result.message
    assert result.failure_reason == ""
    np.testing.assert_array_equal(result.path[0], q_start)
    np.testing.assert_array_equal(result.path[-1], q_goal)
    assert np.all(result.path >= Q_LOWER) and np.all(result.path <= Q_UPPER)
    assert checker.check_configs(result.path).all()
    assert checker.check_edges(result.path[:-1], result.path[1:]).all()


def test_free_straight_line_is_one_edge(wall_checker, q_left):
    q_goal = q_left + np.array([0.4, -0.2, 0.0, 0.3, 0.0, 0.0, 0.5])  # Further left.
    result = _plan(wall_checker, q_left, q_goal)
    _assert_free_path(wall_checker, result, q_left, q_goal)
    assert len(result.path) == 2 and result.iterations == 0
    assert result.path_length == pytest.approx(np.linalg.norm(q_goal - q_left))


def test_blocked_straight_line_goes_around(wall_checker, q_left, q_right):
    assert not wall_checker.check_edge(q_left, q_right)
    result = _plan(wall_checker, q_left, q_right)
    _assert_free_path(wall_checker, result, q_left, q_right)
    assert len(result.path) > 2
    assert result.path_length > np.linalg.norm(q_right - q_left)
    # Every edge query evaluates at least one configuration.
    assert result.collision_checks > result.config_checks + result.edge_checks > 2
    # Shortcutting only ever shortens.
    assert result.path_length <= path_length(result.raw_path) + 1e-9


def test_invalid_start_and_goal_are_named(wall_checker, q_left, q_right):
    in_wall = 0.5 * (q_left + q_right)
    result = _plan(wall_checker, in_wall, q_left)
    assert not result.success and result.failure_reason == "invalid_start"
    assert "wall" in result.message and result.path is None
    result = _plan(wall_checker, q_left, in_wall)
    assert result.failure_reason == "invalid_goal"
    # The message gives each pair's real signed distance, as colliding_pairs does.
    pairs = wall_checker.colliding_pairs(in_wall)
    robot, other, d = pairs[0]
    assert f"{robot}-{other} {d * 1000:.1f} mm" in result.message
    assert "clearance 10 mm" in result.message
    # A goal 5 mm from the wall: invalid at 1 cm, listed at its real distance.
    q = q_left.copy()
    lo, hi = 0.0, 0.5
    for _ in range(30):
        q[0] = 0.5 * (lo + hi)
        pairs = wall_checker.colliding_pairs(q)
        lo, hi = (q[0], hi) if pairs and pairs[0][2] < 0.005 else (lo, q[0])
    result = _plan(wall_checker, q_left, q)
    assert result.failure_reason == "invalid_goal"
    assert "wall 5.0 mm" in result.message  # Not "-5.0" nor "15.0".


def test_out_of_limits(wall_checker):
    q = Q_HOME.copy()
    q[3] = 0.5  # Joint 4's upper limit is -0.0698 rad.
    result = _plan(wall_checker, q, Q_HOME)
    assert result.failure_reason == "start_out_of_limits"
    assert "joint4" in result.message
    assert _plan(wall_checker, Q_HOME, q).failure_reason == "goal_out_of_limits"


@pytest.mark.parametrize(
    "bad, match",
    [
        (np.zeros(6), "7 joint angles"),
        (np.zeros((7, 1)), "7 joint angles"),
        ([0, 0, 0, np.nan, 0, 0, 0], "non-finite"),
        ([0, 0, 0, np.inf, 0, 0, 0], "non-finite"),
        (["a"] * 7, "not a vector of numbers"),
    ],
)
def test_malformed_queries_raise(wall_checker, bad, match):
    with pytest.raises(MalformedQueryError, match=match):
        _plan(wall_checker, bad, Q_HOME)
    with pytest.raises(MalformedQueryError, match="goal"):
        _plan(wall_checker, Q_HOME, bad)


def test_timeout_and_iteration_limit(wall_checker, q_left, q_right):
    # No retreat seeds and a tiny budget: the search must give up, each limit with
    # its own reason (100 us of wall clock: a load can only make it sooner).
    result = _plan(wall_checker, q_left, q_right, time_limit=1e-4, retreat_distance=0)
    assert result.failure_reason == "timeout"
    result = _plan(wall_checker, q_left, q_right, max_iterations=1, retreat_distance=0)
    assert result.failure_reason == "planning_failed"
    assert result.iterations == 1 and "1 iterations" in result.message


def test_deterministic_under_a_seed(wall_checker, q_left, q_right):
    # Force the random search; BUDGET has no wall clock, so the two runs do the
    # same work exactly, however loaded the machine.
    kwargs = dict(retreat_distance=0.0)
    a = _plan(wall_checker, q_left, q_right, seed=3, **kwargs)
    b = _plan(wall_checker, q_left, q_right, seed=3, **kwargs)
    assert a.success and a.iterations > 0
    np.testing.assert_array_equal(a.raw_path, b.raw_path)
    np.testing.assert_array_equal(a.path, b.path)
    counts = ("iterations", "collision_checks", "config_checks", "edge_checks")
    assert [getattr(a, k) for k in counts] == [getattr(b, k) for k in counts]
    c = _plan(wall_checker, q_left, q_right, seed=4, **kwargs)
    assert not np.array_equal(a.raw_path, c.raw_path)


def test_narrow_passage_into_a_cubby():
    # A cubby (open on the robot's side only) with the goal's hand at its opening,
    # pointing in; from home the straight line hits the cubby.
    rng = np.random.default_rng(1)
    scene = MakeBenchmarkScene(6, rng)
    assert {"cubby_back", "cubby_left", "cubby_right", "shelf_top"} <= {
        o.name for o in scene.structure
    }
    config = PlannerConfig()
    checker = MakePandaCollisionChecker(scene=scene, config=config)
    q_goal, _ = SolvePregraspIk(scene=scene, checker=checker, rng=rng)
    assert not checker.check_edge(Q_HOME, q_goal)
    # Within 100 RRT-Connect iterations, about what 1 s of CPU allows on the
    # project's 2-core machine (81-131 per CPU s, docs/planning.md), instead of
    # a wall-clock second that a loaded machine does not give.
    result = _plan(checker, Q_HOME, q_goal, max_iterations=100)
    _assert_free_path(checker, result, Q_HOME, q_goal)


def test_timed_plan_has_trajectory(wall_checker, q_left, q_right):
    result = plan(
        checker=wall_checker,
        q_start=q_left,
        q_goal=q_right,
        config=PlannerConfig(**BUDGET),
        rng=np.random.default_rng(0),
    )
    assert result.success and result.trajectory is not None
    assert result.timing_method in ("spline", "segments")
    np.testing.assert_allclose(result.trajectory.value(0.0).ravel(), q_left, atol=1e-9)
    end = result.trajectory.end_time()
    np.testing.assert_allclose(result.trajectory.value(end).ravel(), q_right, atol=1e-6)
    summary = result.to_json()
    assert summary["success"] and len(summary["path"]) == len(result.path)
    assert (
        summary["duration_s"] == pytest.approx(result.duration) and result.duration > 0
    )
