"""Dense collision checks of motions: sampled arm configurations or a trajectory.

A motion passes when every configuration is free, sampled so that no robot point
moves more than the checker's ``max_displacement`` between samples (the edge
argument of collision_checker.py then covers the gaps). Used to accept smoothed
trajectories and to check executed motions.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.trajectories import Trajectory

from w2s_drake.planning.collision_checker import PandaCollisionChecker


@dc.dataclass
class MotionCheck:
    """Result of a dense motion check."""

    collision_free: bool
    # Configurations checked.
    num_checked: int
    # Index (into the checked samples) and time of the first collision, or None.
    first_collision_index: int | None = None
    first_collision_time: float | None = None
    # (robot body, other body, signed distance m) at the first collision.
    colliding_pairs: list[tuple[str, str, float]] = dc.field(default_factory=list)


def densify(Q: np.ndarray, step) -> tuple[np.ndarray, np.ndarray]:
    """Inserts linear samples so that ``step(dq) <= 1`` between consecutive rows.

    Args:
        Q: (N, 7) configurations.
        step: dq -> the gap's size in units of the allowed gap (e.g. the checker's
            displacement bound over max_displacement).
    Returns:
        (M, 7) samples and, for each, its fractional index into Q (for times).
    """
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    if len(Q) == 1:
        return Q, np.zeros(1)
    pieces, where = [Q[:1]], [np.zeros(1)]
    for k in range(len(Q) - 1):
        n = max(1, int(np.ceil(step(Q[k + 1] - Q[k]))))
        s = np.arange(1, n + 1) / n
        pieces.append(Q[k] + s[:, None] * (Q[k + 1] - Q[k]))
        where.append(k + s)
    return np.concatenate(pieces), np.concatenate(where)


def check_motion(
    *,
    checker: PandaCollisionChecker,
    Q: np.ndarray,
    times: np.ndarray | None = None,
) -> MotionCheck:
    """Checks sampled arm configurations Q (N, 7), filling gaps linearly.

    Args:
        checker: The scene's checker (clearance included).
        Q: Configurations in time order, rad, e.g. logged from a simulation.
        times: (N,) sample times, s, to report the first collision's time.
    """
    dense, where = densify(Q, lambda dq: gap(checker, dq))
    free = checker.check_configs(dense)
    if free.all():
        return MotionCheck(collision_free=True, num_checked=len(dense))
    k = int(np.argmin(free))
    t = None
    if times is not None:
        times = np.asarray(times, dtype=float)
        t = float(np.interp(where[k], np.arange(len(times)), times))
    return MotionCheck(
        collision_free=False,
        num_checked=len(dense),
        first_collision_index=k,
        first_collision_time=t,
        colliding_pairs=checker.colliding_pairs(dense[k]),
    )


def gap(checker: PandaCollisionChecker, dq: np.ndarray) -> np.ndarray:
    """A joint step's displacement bound in units of the checker's allowed gap."""
    return checker.displacement_bound(dq) / checker.max_displacement


def sample_trajectory(trajectory: Trajectory, step) -> tuple[np.ndarray, np.ndarray]:
    """Times and (M, 7) configurations of a trajectory with ``step(dq) <= 1`` gaps.

    Sampled finely first; the gap measure summed over the fine samples bounds it
    between kept samples (with a 0.9 factor for what the fine chords miss).
    """
    t0, t1 = trajectory.start_time(), trajectory.end_time()
    fine_t = np.linspace(t0, t1, 2001)
    fine_q = trajectory.vector_values(fine_t).T
    cum = np.concatenate([[0.0], np.cumsum(step(np.diff(fine_q, axis=0)))])
    n = max(1, int(np.ceil(cum[-1] / 0.9)))
    # Times at equal gap measure along the trajectory.
    t = np.interp(np.linspace(0.0, cum[-1], n + 1), cum, fine_t)
    return t, trajectory.vector_values(t).T


def check_trajectory(
    *, checker: PandaCollisionChecker, trajectory: Trajectory
) -> MotionCheck:
    """Checks a (7-row) joint trajectory densely for collisions."""
    t, Q = sample_trajectory(trajectory, lambda dq: gap(checker, dq))
    return check_motion(checker=checker, Q=Q, times=t)
