"""Certified motions: proofs that a joint-space edge or curve keeps its clearance.

The margin of a configuration q is its smallest signed distance over the robot's
collision pairs minus the clearance that pair must keep (robot-environment pairs the
planner's ``clearance``, robot-robot pairs its ``self_clearance``), m. Every robot
point moves at most ``D(dq) = sum_i R_i |dq_i|`` for a joint step dq
(collision_checker.py bounds R_i from the model), so the margin changes by at most
D(dq) between two configurations: for a robot-environment pair directly; for a
robot-robot pair the bound holds for the outboard link's motion seen from the inboard
link, whose frame the joints between them alone move.

**Interval rule.** A piece of motion between parameters a < b along which no robot
point travels more than L, with margins m_a > 0 and m_b > 0 at its two ends, keeps
its clearance when ``L <= m_a + m_b``: every configuration on it is within travel m_a
of the one at a or within m_b of the one at b. A motion is certified by sampling it so
that every gap meets the rule, halving the gaps that do not.

**Margins, cheaply.** Most samples are far from everything. A Drake boolean check with
every padding raised by ``screen_margin`` (delta) proves ``m >= delta`` where it
passes; only the samples that fail it get the exact margin from Drake's signed
distances. Sampling a straight edge so that no point travels more than 2 delta between
samples certifies it with boolean checks alone wherever it stays delta clear.

This module is only the bookkeeping: the caller provides the motion (``values`` and a
``travel`` bound) and the margin function.
"""

from __future__ import annotations

import dataclasses as dc
from collections.abc import Callable

import numpy as np

# A configuration whose margin is at most this is treated as blocking, m: gaps next
# to it can only be certified by sampling ever closer to it.
MIN_MARGIN = 1e-5


@dc.dataclass
class Motion:
    """A motion q(s), s in [breaks[0], breaks[-1]], with a travel bound.

    Attributes:
        values: s (N,) -> configurations (N, 7).
        travel: (a, b) arrays (N,) -> (N,) bounds on how far any robot point moves
            between q(a) and any q(s), s in [a, b], and on along the whole piece, m.
            Only called on intervals inside one piece (between consecutive breaks).
        breaks: Increasing parameters, the first and last its ends.
    """

    values: Callable[[np.ndarray], np.ndarray]
    travel: Callable[[np.ndarray, np.ndarray], np.ndarray]
    breaks: np.ndarray
    # True when travel(a, c) = travel(a, b) + travel(b, c) (an integral of a speed
    # bound): the first samples are then placed at equal steps of travel.
    additive: bool = False


def StraightMotion(
    q1: np.ndarray,
    q2: np.ndarray,
    joint_reach: np.ndarray,
    local_reach: tuple[np.ndarray, np.ndarray] | None = None,
) -> Motion:
    """The straight joint-space edge q(s) = q1 + s (q2 - q1), s in [0, 1].

    Args:
        joint_reach: R (7,), m: the configuration-independent reach bounds.
        local_reach: Optional (r1, r2), each (7,), m: bounds of every robot point's
            distance from each arm axis at q1 and at q2 (local_reach.py). Along the
            edge that distance is then at most ``min(R_i, r1_i + c_i s,
            r2_i + c_i (1 - s))`` with ``c_i = sum_{j > i} R_j |dq_j|``, which
            bounds each gap's travel more tightly than R alone near the ends.
    """
    dq = np.asarray(q2, dtype=float) - q1
    a = np.abs(dq)
    length = float(a @ joint_reach)
    if local_reach is None:

        def travel(s0, s1):
            return length * (np.asarray(s1) - s0)
    else:
        r1, r2 = (
            np.minimum(np.asarray(r, dtype=float), joint_reach) for r in local_reach
        )
        weighted = a * joint_reach
        c = np.cumsum(weighted[::-1])[::-1] - weighted
        # Where the two ends' bounds cross: the envelope's largest value.
        peak_at = np.where(c > 0, (r2 - r1 + c) / np.where(c > 0, 2 * c, 1.0), 0.5)

        # The envelope f_i(s) is piecewise linear: its kinks are where each end's
        # bound reaches R_i and where the two ends' bounds cross.
        with np.errstate(divide="ignore", invalid="ignore"):
            kinks = np.stack(
                [(joint_reach - r1) / c, peak_at, 1 - (joint_reach - r2) / c]
            )
        kinks = np.where(np.isfinite(kinks), kinks, 0.5)

        def envelope(t):
            return np.minimum(np.minimum(r1 + c * t, r2 + c * (1 - t)), joint_reach)

        def travel(s0, s1):
            # The integral of sum_i |dq_i| f_i over [s0, s1]: exact (trapezoids
            # between the kinks), so travels of adjacent intervals add up.
            s0, s1 = np.asarray(s0, dtype=float), np.asarray(s1, dtype=float)
            lo, hi = s0[:, None, None], s1[:, None, None]
            t = np.concatenate(
                [
                    np.broadcast_to(lo, lo.shape[:1] + (1, 7)),
                    np.clip(kinks[None], lo, hi),
                ]
                + [np.broadcast_to(hi, hi.shape[:1] + (1, 7))],
                axis=1,
            )
            t = np.sort(t, axis=1)  # (G, 5, 7)
            f = envelope(t)
            area = (0.5 * (f[:, 1:] + f[:, :-1]) * np.diff(t, axis=1)).sum(axis=1)
            return area @ a

    return Motion(
        values=lambda s: q1 + np.asarray(s)[:, None] * dq,
        travel=travel,
        breaks=np.array([0.0, 1.0]),
        additive=True,
    )


def PolynomialMotion(trajectory, breaks: np.ndarray, joint_reach: np.ndarray) -> Motion:
    """A 7-row trajectory whose first derivative is quadratic between its breaks.

    Piecewise cubics (PiecewisePolynomial) and cubic B-splines (between knots) are.
    On [a, b] inside one piece, |q_i'| is largest at a, at b or where the (linear)
    second derivative crosses zero, so the travel bound is exact in each joint:
    ``(b - a) sum_i R_i max |q_i'|``.
    """
    first = trajectory.MakeDerivative(1)
    second = trajectory.MakeDerivative(2)

    def travel(a, b):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        # Evaluate slightly inside the interval so a value at a break is the piece's.
        eps = 1e-12 * np.maximum(1.0, np.abs(b))
        a_in, b_in = np.minimum(a + eps, b), np.maximum(b - eps, a)
        d_a, d_b = _values(first, a_in), _values(first, b_in)
        dd_a, dd_b = _values(second, a_in), _values(second, b_in)
        peak = np.maximum(np.abs(d_a), np.abs(d_b))
        # Where q_i'' (linear on the piece) changes sign, q_i' has its extremum.
        crossing = dd_a * dd_b < 0
        if crossing.any():
            u = dd_a / np.where(crossing, dd_a - dd_b, 1.0)  # Fraction of [a, b].
            s = a[:, None] + np.clip(u, 0.0, 1.0) * (b - a)[:, None]
            rows, cols = np.nonzero(crossing)
            d_s = _values(first, s[rows, cols])[np.arange(len(rows)), cols]
            peak[rows, cols] = np.maximum(peak[rows, cols], np.abs(d_s))
        return (b - a) * (peak @ joint_reach)

    return Motion(
        values=lambda s: _values(trajectory, np.asarray(s, dtype=float)),
        travel=travel,
        breaks=np.asarray(breaks, dtype=float),
    )


def _values(trajectory, s: np.ndarray) -> np.ndarray:
    """(N,) parameters -> (N, rows) values."""
    return np.atleast_2d(trajectory.vector_values(np.asarray(s, dtype=float))).T


def certify(
    motion: Motion,
    margins: Callable[[np.ndarray], np.ndarray],
    *,
    gap: float,
    max_refinements: int = 128,
) -> tuple[bool, int]:
    """Proves a motion keeps its clearance (the interval rule), or finds it may not.

    The motion is sampled so that no gap's travel exceeds ``gap`` (2 delta: gaps
    between two samples that pass the boolean screen then need nothing more),
    sampled coarse to fine in batches that double (4, 8, 16, ...) so that a blocked
    motion stops early wherever it is blocked; gaps that fail the rule are halved,
    all of them at once in one batch per round.

    Args:
        motion: The motion.
        margins: Configurations (N, 7) -> lower bounds of their margins (N,), m.
        gap: Largest travel between initial samples, m.
        max_refinements: Samples added by halving before giving up (not certified).
    Returns:
        (certified, number of configurations whose margin was asked for).
    """
    s = _initial_samples(motion, gap)
    order = _bisection_order(len(s))
    m = np.empty(len(s))
    asked, start, size = 0, 0, 4
    while start < len(order):
        batch = order[start : start + size]
        m[batch] = margins(motion.values(s[batch]))
        asked += len(batch)
        if (m[batch] <= MIN_MARGIN).any():
            return False, asked
        start, size = start + size, 2 * size
    # Halve the gaps that the rule does not yet cover, all at once per round.
    a, b, m_a, m_b = s[:-1], s[1:], m[:-1], m[1:]
    added = 0
    while True:
        bad = motion.travel(a, b) > m_a + m_b
        if not bad.any():
            return True, asked
        a, b, m_a, m_b = a[bad], b[bad], m_a[bad], m_b[bad]
        added += len(a)
        if added > max_refinements:
            return False, asked
        mid = 0.5 * (a + b)
        m_mid = margins(motion.values(mid))
        asked += len(mid)
        if (m_mid <= MIN_MARGIN).any():
            return False, asked
        a, b = np.concatenate([a, mid]), np.concatenate([mid, b])
        m_a, m_b = np.concatenate([m_a, m_mid]), np.concatenate([m_mid, m_b])


def _initial_samples(motion: Motion, gap: float, sub: int = 32) -> np.ndarray:
    """Parameters with every piece split so that each gap's travel is <= gap.

    For an additive travel bound, each piece's travel is summed over ``sub`` equal
    sub-intervals and the samples placed at equal steps of that sum (denser where
    the bound is larger); otherwise at equal steps of the parameter.
    """
    breaks = motion.breaks
    if not motion.additive:
        travel = motion.travel(breaks[:-1], breaks[1:])
        pieces = []
        for k, t in enumerate(travel):
            n = max(1, int(np.ceil(t / gap)))
            pieces.append(np.linspace(breaks[k], breaks[k + 1], n + 1)[:-1])
        pieces.append(breaks[-1:])
        return np.concatenate(pieces)
    u = np.linspace(0.0, 1.0, sub + 1)
    grid = breaks[:-1, None] + u[None, :] * np.diff(breaks)[:, None]  # (P, sub + 1)
    parts = motion.travel(grid[:, :-1].ravel(), grid[:, 1:].ravel()).reshape(-1, sub)
    cum = np.concatenate([np.zeros((len(grid), 1)), np.cumsum(parts, axis=1)], axis=1)
    pieces = []
    for k in range(len(grid)):
        n = max(1, int(np.ceil(cum[k, -1] / gap)))
        targets = np.arange(1, n) * (cum[k, -1] / n)
        pieces.append(
            np.concatenate([grid[k, :1], np.interp(targets, cum[k], grid[k])])
        )
    pieces.append(breaks[-1:])
    return np.concatenate(pieces)


def _bisection_order(n: int) -> np.ndarray:
    """Indices 0..n-1: both ends first, then the interior coarse to fine."""
    if n <= 2:
        return np.arange(n)
    k = np.arange(1, n - 1)
    bits = max(1, int(np.ceil(np.log2(n - 1))))
    scaled = np.floor(k / (n - 1) * (1 << bits)).astype(np.int64)
    reversed_bits = np.zeros_like(scaled)
    for b in range(bits):
        reversed_bits |= ((scaled >> b) & 1) << (bits - 1 - b)
    return np.concatenate([[0, n - 1], k[np.argsort(reversed_bits, kind="stable")]])


def advance(
    dq: np.ndarray,
    joint_reach: np.ndarray,
    reach_1: np.ndarray | None,
    s: float,
    margin: float,
) -> float:
    """How far (in s) the edge q1 + s dq may advance from s on q(s)'s margin alone.

    Conservative advancement: every configuration within robot-point travel
    ``margin`` of q(s) keeps the clearance. With the configuration-independent
    bound the step is ``margin / sum_i R_i |dq_i|``. With ``reach_1`` (r at q1,
    local_reach.py) each point's distance from axis i is at most
    ``f_i(t) = min(R_i, r1_i + c_i t)`` (StraightMotion's envelope without the far
    end), so the speed bound v(t) = sum_i |dq_i| f_i(t) is concave and
    nondecreasing, and the travel from s to s + h is at most
    ``h v(s) + h^2 v'(s+) / 2``; the step solves that for ``margin``. The larger
    of the two (both sound) is returned.

    Returns:
        h >= 0: q(s'') keeps the clearance for every s'' in [s, s + h].
    """
    a = np.abs(np.asarray(dq, dtype=float))
    length = float(a @ joint_reach)
    if length == 0.0:
        return np.inf
    h = margin / length
    if reach_1 is None:
        return h
    r1 = np.minimum(np.asarray(reach_1, dtype=float), joint_reach)
    weighted = a * joint_reach
    c = np.cumsum(weighted[::-1])[::-1] - weighted
    f = r1 + c * s
    growing = f < joint_reach
    v = float(a @ np.minimum(f, joint_reach))
    slope = float(a[growing] @ c[growing])
    # The positive root of slope h^2 / 2 + v h - margin = 0, written stably.
    root = 2 * margin / (v + np.sqrt(v * v + 2 * slope * margin)) if v > 0 else h
    return max(h, float(root))
