import numpy as np
import pytest

pytest.importorskip("ompl")

from w2s_drake.planning.ompl_baseline import OmplRrtConnect  # noqa: E402


def test_ompl_goes_around_the_wall_with_our_checker(wall_checker, q_left, q_right):
    planner = OmplRrtConnect(checker=wall_checker, max_step=1.0, seed=1)
    wall_checker.reset_counters()
    result = planner.plan(q_left, q_right, time_limit=2.0)
    assert result.success, result.status
    np.testing.assert_allclose(result.path[0], q_left)
    np.testing.assert_allclose(result.path[-1], q_right)
    # OMPL asked our checker, and its path passes our checks.
    assert wall_checker.edge_checks > 0
    assert wall_checker.check_edges(result.path[:-1], result.path[1:]).all()
    # A second query on the same set-up works too.
    assert planner.plan(q_right, q_left, time_limit=2.0).success
