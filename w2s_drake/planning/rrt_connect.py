"""RRT-Connect (Kuffner & LaValle 2000) in the Panda's 7 arm joints.

Written here because pydrake has no sampling-based planner; every collision query
goes to Drake's SceneGraphCollisionChecker through PandaCollisionChecker. Two trees,
rooted at start and goal, take turns: one extends towards a random sample by at most
``max_step``, the other then connects greedily to the new node. Both moves ask the
checker for the certified free fraction of their edge (``extend_edge``: Drake's
``MeasureEdgeCollisionFree`` in C++ behind the screen, conservative advancement on
distances from a node inside it): the node lands at the furthest certified point, so
an extension or connection costs one or a few Python round trips, not one per step.
Each node keeps the lower bound of its margin that its move reported (the screen's
delta, or the advancement's exact margin), so a move starting from it does not
check it again.
"""

from __future__ import annotations

import dataclasses as dc
import time

import numpy as np

from w2s_drake.planning.collision_checker import PandaCollisionChecker


class _Tree:
    """Nodes (rows of ``q``) with parent links; brute-force nearest neighbour.

    Starts as a chain: ``chain[0]`` is the root, each next row the child of the last.
    """

    def __init__(self, chain: np.ndarray, capacity: int = 256):
        chain = np.atleast_2d(chain)
        capacity = max(capacity, 2 * len(chain))
        self.q = np.empty((capacity, chain.shape[1]))
        self.parent = np.empty(capacity, dtype=np.int64)
        # A lower bound of each node's margin (m), NaN where not known: a node is
        # then not checked again when a move starts from it.
        self.margin = np.full(capacity, np.nan)
        self.n = len(chain)
        self.q[: self.n] = chain
        self.parent[: self.n] = np.arange(-1, self.n - 1)

    def add(self, q: np.ndarray, parent: int, margin: float = np.nan) -> int:
        if self.n == len(self.q):  # Grow geometrically.
            self.q = np.concatenate([self.q, np.empty_like(self.q)])
            self.parent = np.concatenate([self.parent, np.empty_like(self.parent)])
            self.margin = np.concatenate([self.margin, np.full(self.n, np.nan)])
        self.q[self.n], self.parent[self.n] = q, parent
        self.margin[self.n] = margin
        self.n += 1
        return self.n - 1

    def known_margin(self, i: int) -> float | None:
        m = float(self.margin[i])
        return None if np.isnan(m) else m

    def nearest(self, q: np.ndarray) -> int:
        d = self.q[: self.n] - q
        return int(np.argmin(np.einsum("ij,ij->i", d, d)))

    def path_to_root(self, i: int) -> list[np.ndarray]:
        path = []
        while i >= 0:
            path.append(self.q[i].copy())
            i = int(self.parent[i])
        return path


@dc.dataclass
class RrtResult:
    """Outcome of one RRT-Connect search."""

    # Waypoints from start to goal (K, 7), or None when no path was found.
    path: np.ndarray | None
    # "solved", "timeout" (the deadline passed) or "iterations" (max_iterations hit).
    status: str
    iterations: int
    # Nodes in both trees together.
    nodes: int


def rrt_connect(
    *,
    checker: PandaCollisionChecker,
    q_start: np.ndarray,
    q_goal: np.ndarray,
    rng: np.random.Generator,
    max_step: float,
    goal_bias: float,
    max_iterations: int,
    deadline: float,
    start_chain: np.ndarray | None = None,
    goal_chain: np.ndarray | None = None,
) -> RrtResult:
    """Searches a collision-free path; start and goal must be free and in limits.

    Args:
        checker: Collision queries in the arm joints.
        q_start, q_goal: (7,) rad.
        rng: The only source of randomness (same seed, same tree).
        max_step: Longest extension, rad (Euclidean in 7-d).
        goal_bias: Probability of extending towards the other tree's root.
        max_iterations: Iteration cap.
        deadline: ``time.perf_counter()`` value after which the search gives up
            (``float("inf")``: never; max_iterations alone bounds it).
        start_chain, goal_chain: Optional collision-free chains (M, 7) that begin
            at q_start / q_goal (e.g. hand_retreat's), seeding the two trees.
    """
    lower, upper = checker.q_lower, checker.q_upper
    # Nodes closer than one edge step to their parent add nothing.
    min_progress = checker.edge_step
    tree_a = _Tree(q_start if start_chain is None else start_chain)
    tree_b = _Tree(q_goal if goal_chain is None else goal_chain)
    a_is_start = True
    # Seeded trees may already see each other: try their tips first.
    if (start_chain is not None and len(start_chain) > 1) or (
        goal_chain is not None and len(goal_chain) > 1
    ):
        if checker.check_edge(tree_a.q[tree_a.n - 1], tree_b.q[tree_b.n - 1]):
            path = tree_a.path_to_root(tree_a.n - 1)[::-1]
            path = np.array(path + tree_b.path_to_root(tree_b.n - 1))
            return RrtResult(path, "solved", 0, tree_a.n + tree_b.n)
    for iteration in range(1, max_iterations + 1):
        if time.perf_counter() > deadline:
            return RrtResult(None, "timeout", iteration - 1, tree_a.n + tree_b.n)
        if rng.random() < goal_bias:
            q_target = tree_b.q[0]
        else:
            q_target = rng.uniform(lower, upper)
        # Extend tree a towards the target by at most max_step.
        i_near = tree_a.nearest(q_target)
        q_near = tree_a.q[i_near]
        step = q_target - q_near
        length = float(np.linalg.norm(step))
        if length > max_step:
            step *= max_step / length
            length = max_step
        alpha, m_new = checker.extend_edge(
            q_near, q_near + step, tree_a.known_margin(i_near)
        )
        if alpha * length >= min_progress:
            q_new = q_near + alpha * step
            i_new = tree_a.add(q_new, i_near, m_new)
            # Connect tree b greedily to the new node (no step limit).
            j_near = tree_b.nearest(q_new)
            q_from = tree_b.q[j_near]
            beta, m_reached = checker.extend_edge(
                q_from, q_new, tree_b.known_margin(j_near)
            )
            if beta >= 1.0:
                path_a = tree_a.path_to_root(i_new)[::-1]
                path_b = tree_b.path_to_root(j_near)
                path = np.array(path_a + path_b)
                if not a_is_start:
                    path = path[::-1]
                return RrtResult(path, "solved", iteration, tree_a.n + tree_b.n)
            if beta * np.linalg.norm(q_new - q_from) >= min_progress:
                tree_b.add(q_from + beta * (q_new - q_from), j_near, m_reached)
        tree_a, tree_b = tree_b, tree_a
        a_is_start = not a_is_start
    return RrtResult(None, "iterations", max_iterations, tree_a.n + tree_b.n)
