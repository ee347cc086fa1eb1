"""Path shortcutting: greedy vertex skipping, then random corner cuts.

Every replacement segment is checked with the collision checker at its edge step, so a
shortcut path is exactly as safe as the path it replaces.
"""

from __future__ import annotations

import time

import numpy as np

from w2s_drake.planning.collision_checker import PandaCollisionChecker


def path_length(path: np.ndarray) -> float:
    """Sum of the segments' Euclidean joint-space lengths, rad."""
    path = np.asarray(path)
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def greedy_shortcut(
    path: np.ndarray,
    checker: PandaCollisionChecker,
    *,
    ends_blocked: bool = False,
    deadline: float = float("inf"),
) -> np.ndarray:
    """From each kept waypoint, jumps to the furthest later waypoint it sees freely.

    Candidates are tried from the goal backwards: blocked edges are cheap (the
    checker's bisection order finds a blocking obstacle in its first batches), free
    ones cost their full length, so this order checks one free edge per jump.

    Args:
        path: (K, 7) waypoints whose consecutive edges are collision free.
        ends_blocked: The edge from the first to the last waypoint is known to be
            blocked (the planner tried it first): it is not checked again.
        deadline: ``time.perf_counter()`` value after which the remaining
            waypoints are kept as they are.
    Returns:
        (K', 7) waypoints, K' <= K, same start and goal.
    """
    path = np.asarray(path)
    kept = [0]
    i = 0
    while i < len(path) - 1:
        if time.perf_counter() > deadline:
            kept.extend(range(i + 1, len(path)))
            break
        j = len(path) - 1
        if i == 0 and ends_blocked and j > 1:
            j -= 1
        # An existing edge (j = i + 1) is known to be free: no check needed.
        while j > i + 1 and not checker.check_edge(path[i], path[j]):
            j -= 1
        kept.append(j)
        i = j
    return path[kept]


def random_shortcut(
    path: np.ndarray,
    checker: PandaCollisionChecker,
    *,
    iterations: int,
    rng: np.random.Generator,
    deadline: float,
) -> np.ndarray:
    """Tries ``iterations`` random corner cuts.

    Each picks an interior waypoint and one point on each of its two segments
    (uniform fractions) and replaces the corner by the straight edge between them
    when that edge is free. Cuts stay local, so their edges are short and cheap to
    check; greedy_shortcut has already removed the long detours.
    """
    path = np.asarray(path, dtype=float)
    for _ in range(iterations):
        if len(path) < 3 or time.perf_counter() > deadline:
            break
        k = int(rng.integers(1, len(path) - 1))
        u1, u2 = rng.uniform(0.0, 1.0, 2)
        q1 = path[k] + u1 * (path[k - 1] - path[k])
        q2 = path[k] + u2 * (path[k + 1] - path[k])
        if checker.check_edge(q1, q2):
            # q1 and q2 lie on checked segments, so the new path is free.
            path = np.concatenate([path[:k], [q1, q2], path[k + 1 :]])
            path = _drop_duplicates(path)
    return path


def _drop_duplicates(path: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    keep = np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1) > tol])
    return path[keep]
