import math

import numpy as np
import pytest

pytest.importorskip("ompl")

from w2s_drake.planning.ompl_baseline import OmplRrtConnect  # noqa: E402
from w2s_drake.robot.panda import Q_HOME, Q_LOWER, Q_UPPER  # noqa: E402

# An iteration cap and no wall clock, so that a loaded machine cannot fail the
# query: OMPL solved 200 of 200 wall queries in at most 79 iterations (median 22).
MAX_ITERATIONS = 1000


def test_ompl_goes_around_the_wall_with_our_checker(wall_checker, q_left, q_right):
    planner = OmplRrtConnect(checker=wall_checker, max_step=1.0, seed=1)
    wall_checker.reset_counters()
    result = planner.plan(q_left, q_right, max_iterations=MAX_ITERATIONS)
    assert result.success, result.status
    assert 1 <= result.iterations <= MAX_ITERATIONS
    np.testing.assert_allclose(result.path[0], q_left)
    np.testing.assert_allclose(result.path[-1], q_right)
    # OMPL asked our checker, and its path passes our checks.
    assert wall_checker.edge_checks > 0
    assert wall_checker.check_edges(result.path[:-1], result.path[1:]).all()
    # A second query on the same set-up works too.
    assert planner.plan(q_right, q_left, max_iterations=MAX_ITERATIONS).success


class _NoMotion:
    """A checker under which every configuration is free and no motion is: the
    trees never grow, so only the budget ends the search."""

    q_lower, q_upper = Q_LOWER, Q_UPPER

    def check_config(self, q) -> bool:
        return True

    def check_edge(self, q1, q2) -> bool:
        return False


def test_the_iteration_cap_ends_a_search_without_a_clock():
    planner = OmplRrtConnect(checker=_NoMotion(), max_step=1.0, seed=1)
    result = planner.plan(Q_HOME + 0.1, Q_HOME - 0.1, max_iterations=7)
    assert not result.success and result.status == "Timeout"
    assert result.iterations == 7 and result.path is None
    # Both bounds: whichever comes first ends the search, here the clock (20 ms
    # are a few thousand of these iterations; a million would be seconds).
    result = planner.plan(Q_HOME + 0.1, Q_HOME - 0.1, 0.02, max_iterations=10**6)
    assert not result.success and 0 < result.iterations < 10**6
    with pytest.raises(ValueError, match="finite time_limit or a max_iterations"):
        planner.plan(Q_HOME + 0.1, Q_HOME - 0.1, math.inf)
    with pytest.raises(ValueError, match="max_iterations: must be an integer >= 1"):
        planner.plan(Q_HOME + 0.1, Q_HOME - 0.1, max_iterations=0)
