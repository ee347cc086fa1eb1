"""Certified checks of motions: sampled arm configurations or a trajectory.

A motion passes when edge_certificate.certify proves that it keeps the checker's
clearance everywhere: sampled configurations are joined by straight joint-space
segments (a log's samples are taken as close enough that the arm moved straight
between them); a trajectory's geometric path (a piecewise cubic or a cubic B-spline
in its own parameter) is certified with exact bounds on its derivative, so no
sampling density has to be trusted. Used to accept smoothed trajectories and to check
executed motions.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.trajectories import (
    BsplineTrajectory,
    CompositeTrajectory,
    PathParameterizedTrajectory,
    PiecewisePolynomial,
    Trajectory,
)

from w2s_drake.planning.collision_checker import PandaCollisionChecker
from w2s_drake.planning.edge_certificate import (
    MIN_MARGIN,
    Motion,
    PolynomialMotion,
    certify,
)


@dc.dataclass
class MotionCheck:
    """Result of a certified motion check."""

    # True iff the whole motion is proved to keep the clearance.
    collision_free: bool
    # Configurations whose margin was asked for.
    num_checked: int
    # Index (into the motion's samples) and time of the first configuration found
    # inside the clearance (or, when none was found but the proof failed, of the
    # closest one), or None.
    first_collision_index: int | None = None
    first_collision_time: float | None = None
    # (robot body, other body, signed distance m) there, pairs inside the clearance.
    colliding_pairs: list[tuple[str, str, float]] = dc.field(default_factory=list)


def PolylineMotion(Q: np.ndarray, joint_reach: np.ndarray) -> Motion:
    """Straight segments through the rows of Q (N, 7), parameter s in [0, N - 1]."""
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    if len(Q) == 1:
        Q = np.concatenate([Q, Q])
    lengths = np.abs(np.diff(Q, axis=0)) @ joint_reach

    def values(s):
        s = np.asarray(s, dtype=float)
        k = np.clip(np.floor(s).astype(int), 0, len(Q) - 2)
        u = (s - k)[:, None]
        return (1 - u) * Q[k] + u * Q[k + 1]

    def travel(a, b):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        # a and b lie in one segment: the one holding their midpoint.
        k = np.clip(np.floor(0.5 * (a + b)).astype(int), 0, len(Q) - 2)
        return lengths[k] * (b - a)

    return Motion(values=values, travel=travel, breaks=np.arange(len(Q), dtype=float))


def check_motion(
    *,
    checker: PandaCollisionChecker,
    Q: np.ndarray,
    times: np.ndarray | None = None,
) -> MotionCheck:
    """Certifies sampled arm configurations Q (N, 7), joined by straight segments.

    Args:
        checker: The scene's checker (clearance included).
        Q: Configurations in time order, rad, e.g. logged from a simulation.
        times: (N,) sample times, s, to report the first collision's time.
    """
    Q = np.atleast_2d(np.asarray(Q, dtype=float))
    motion = PolylineMotion(Q, checker.bounds.joint_reach)
    certified, asked = certify(motion, checker.margins, gap=checker.max_displacement)
    if certified:
        return MotionCheck(collision_free=True, num_checked=asked)
    s, q = _first_violation(checker, motion)
    t = None
    if times is not None:
        times = np.asarray(times, dtype=float)
        t = float(np.interp(s, np.arange(len(times)), times))
    return MotionCheck(
        collision_free=False,
        num_checked=asked,
        first_collision_index=int(round(s)),
        first_collision_time=t,
        colliding_pairs=checker.colliding_pairs(q),
    )


def _first_violation(
    checker: PandaCollisionChecker, motion: Motion
) -> tuple[float, np.ndarray]:
    """The parameter and configuration of the first sample with no margin (dense).

    Sampled at a quarter of the checker's gap; when no sample is inside the
    clearance (the proof ran out of refinements), the one with the smallest margin.
    """
    b = motion.breaks
    n = np.maximum(
        1, np.ceil(motion.travel(b[:-1], b[1:]) / (0.25 * checker.max_displacement))
    )
    s = np.concatenate(
        [np.linspace(b[k], b[k + 1], int(n[k]) + 1)[:-1] for k in range(len(n))]
        + [b[-1:]]
    )
    Q = motion.values(s)
    m = checker.margins(Q)
    inside = np.flatnonzero(m <= MIN_MARGIN)
    k = int(inside[0]) if len(inside) else int(np.argmin(m))
    return float(s[k]), Q[k]


def _motions(trajectory: Trajectory, joint_reach: np.ndarray) -> list:
    """The geometric pieces of a trajectory, each with its time scaling (or None).

    A PathParameterizedTrajectory is its path (in the path's parameter); a
    CompositeTrajectory its segments; a PiecewisePolynomial or a BsplineTrajectory
    itself (broken at its segment times or distinct knots).

    Raises:
        ValueError: another kind of trajectory (no exact derivative bound).
    """
    if isinstance(trajectory, CompositeTrajectory):
        pieces = []
        for k in range(trajectory.get_number_of_segments()):
            pieces += _motions(trajectory.segment(k), joint_reach)
        return pieces
    if isinstance(trajectory, PathParameterizedTrajectory):
        return [
            (path, trajectory.time_scaling())
            for path, _ in _motions(trajectory.path(), joint_reach)
        ]
    if isinstance(trajectory, PiecewisePolynomial):
        breaks = np.asarray(trajectory.get_segment_times())
        return [(PolynomialMotion(trajectory, breaks, joint_reach), None)]
    if isinstance(trajectory, BsplineTrajectory):
        knots = np.unique(np.asarray(trajectory.basis().knots()))
        t0, t1 = trajectory.start_time(), trajectory.end_time()
        breaks = np.unique(np.clip(knots, t0, t1))
        return [(PolynomialMotion(trajectory, breaks, joint_reach), None)]
    raise ValueError(
        f"cannot certify a {type(trajectory).__name__}: need piecewise polynomials, "
        "B-splines, or path-parameterised or composite trajectories of them"
    )


def check_trajectory(
    *, checker: PandaCollisionChecker, trajectory: Trajectory
) -> MotionCheck:
    """Certifies a (7-row) joint trajectory's geometric path (module docstring)."""
    asked = 0
    for motion, scaling in _motions(trajectory, checker.bounds.joint_reach):
        certified, n = certify(motion, checker.margins, gap=checker.max_displacement)
        asked += n
        if certified:
            continue
        s, q = _first_violation(checker, motion)
        t = s if scaling is None else _time_of(scaling, s)
        return MotionCheck(
            collision_free=False,
            num_checked=asked,
            first_collision_time=float(t),
            colliding_pairs=checker.colliding_pairs(q),
        )
    return MotionCheck(collision_free=True, num_checked=asked)


def _time_of(scaling: Trajectory, s: float) -> float:
    """The time at which a (monotone) time scaling s(t) reaches s."""
    t = np.linspace(scaling.start_time(), scaling.end_time(), 2001)
    return float(np.interp(s, np.asarray(scaling.vector_values(t)).ravel(), t))
