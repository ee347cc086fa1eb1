import numpy as np

from w2s_drake.planning.shortcutting import (
    greedy_shortcut,
    path_length,
    random_shortcut,
)


def _free(checker, path):
    return checker.check_edges(path[:-1], path[1:]).all()


def test_greedy_drops_needless_waypoints(wall_checker, q_left):
    q_goal = q_left + np.array([0.4, -0.2, 0.0, 0.3, 0.0, 0.0, 0.5])
    s = np.linspace(0.0, 1.0, 6)[:, None]
    wiggle = np.sin(np.pi * s) * np.array([0.0, -0.3, 0.0, 0.3, 0.0, 0.0, 0.0])
    path = q_left + s * (q_goal - q_left) + wiggle
    assert _free(wall_checker, path)
    short = greedy_shortcut(path, wall_checker)
    np.testing.assert_array_equal(short[[0, -1]], path[[0, -1]])
    assert len(short) == 2 and path_length(short) < path_length(path)


def test_greedy_keeps_what_it_must(wall_checker, q_left, q_right):
    # Around the wall (over its top): the straight edge is blocked, so a waypoint
    # has to stay.
    over = 0.5 * (q_left + q_right) + np.array([0.0, -0.9, 0.0, 0.9, 0.0, -0.3, 0.0])
    path = np.array(
        [q_left, 0.5 * (q_left + over), over, 0.5 * (over + q_right), q_right]
    )
    assert _free(wall_checker, path) and not wall_checker.check_edge(q_left, q_right)
    short = greedy_shortcut(path, wall_checker, ends_blocked=True)
    assert 2 < len(short) <= len(path) and _free(wall_checker, short)


def test_random_corner_cuts_shorten_and_stay_free(wall_checker, q_left):
    q_goal = q_left + np.array([0.4, -0.2, 0.0, 0.3, 0.0, 0.0, 0.5])
    corner = 0.5 * (q_left + q_goal) + np.array([0.0, -0.4, 0.0, 0.4, 0.0, 0.2, 0.0])
    path = np.array([q_left, corner, q_goal])
    assert _free(wall_checker, path)
    rng = np.random.default_rng(0)
    cut = random_shortcut(path, wall_checker, iterations=10, rng=rng, deadline=np.inf)
    assert path_length(cut) < path_length(path)
    assert _free(wall_checker, cut)
    np.testing.assert_array_equal(cut[[0, -1]], path[[0, -1]])


def test_greedy_stops_at_the_deadline(wall_checker, q_left):
    q_goal = q_left + np.array([0.4, -0.2, 0.0, 0.3, 0.0, 0.0, 0.5])
    path = q_left + np.linspace(0.0, 1.0, 5)[:, None] * (q_goal - q_left)
    wall_checker.reset_counters()
    kept = greedy_shortcut(path, wall_checker, deadline=0.0)
    np.testing.assert_array_equal(kept, path)
    assert wall_checker.edge_checks == 0
