import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from w2s_drake.planning.edge_certificate import (
    PolynomialMotion,
    StraightMotion,
    certify,
)
from w2s_drake.planning.motion_check import check_trajectory
from w2s_drake.planning.time_parameterisation import TimeSpline

# A toy robot: one point moving with joint 1 at 1 m/rad, an obstacle at q_1 = 0.
REACH = np.array([1.0, 0, 0, 0, 0, 0, 0])


def _margins_around(center: float, radius: float, cap: float = 0.05):
    """Margins of a point at q_1 from a ball around ``center``, known up to cap."""
    return lambda Q: np.minimum(np.abs(np.atleast_2d(Q)[:, 0] - center) - radius, cap)


def _q(x: float) -> np.ndarray:
    q = np.zeros(7)
    q[0] = x
    return q


def test_straight_motion_through_an_obstacle_is_rejected():
    margins = _margins_around(0.0, 0.001)
    motion = StraightMotion(_q(-0.5), _q(0.5), REACH)
    certified, asked = certify(motion, margins, gap=0.02)
    # Refused after the first batches (the blocked middle comes third).
    assert not certified and asked <= 4


def test_gaps_are_halved_until_the_margins_cover_them():
    # Coarse samples (gap 0.3) cannot prove a motion ending 1 mm from the ball;
    # halving near that end does.
    margins = _margins_around(0.0, 0.1)
    motion = StraightMotion(_q(0.101), _q(0.9), REACH)
    certified, asked = certify(motion, margins, gap=0.3)
    assert certified and asked > 4
    # Too few refinements allowed: not proved (conservative), never wrongly proved.
    certified, _ = certify(motion, margins, gap=0.3, max_refinements=2)
    assert not certified


def test_polynomial_travel_bounds_every_sub_interval():
    rng = np.random.default_rng(0)
    breaks = np.array([0.0, 0.4, 1.0, 1.7])
    knots = rng.normal(0.0, 1.0, (7, 4))
    spline = PiecewisePolynomial.CubicShapePreserving(breaks, knots, True)
    reach = rng.uniform(0.2, 1.2, 7)
    motion = PolynomialMotion(spline, breaks, reach)
    for k in range(3):
        a, b = breaks[k], breaks[k + 1]
        bound = motion.travel(np.array([a]), np.array([b]))[0]
        s = np.linspace(a, b, 400)
        q = spline.vector_values(s).T
        # Any configuration on the piece is within the bound of its start.
        assert (np.abs(q - q[0]) @ reach).max() <= bound + 1e-9
        # And the bound is not loose by more than the curve's wiggle.
        arc = (np.abs(np.diff(q, axis=0)) @ reach).sum()
        assert bound <= 3.0 * arc + 1e-9


def test_smoothed_trajectory_is_certified_or_refused(wall_checker, q_left, q_right):
    # A spline over the wall: whatever the certificate says is true densely.
    over = 0.5 * (q_left + q_right) + np.array([0.0, -0.6, 0.0, 0.6, 0.0, -0.2, 0.0])
    timed = TimeSpline(np.array([q_left, over, q_right]))
    check = check_trajectory(checker=wall_checker, trajectory=timed.trajectory)
    t = np.linspace(timed.trajectory.start_time(), timed.trajectory.end_time(), 1500)
    Q = timed.trajectory.vector_values(t).T
    dense = min(wall_checker.exact_margin(q) for q in Q)
    if check.collision_free:
        assert dense >= 0
    else:
        assert check.first_collision_time is not None
    # A spline cutting through the wall is refused, naming it.
    through = TimeSpline(np.array([q_left, 0.5 * (q_left + q_right), q_right]))
    check = check_trajectory(checker=wall_checker, trajectory=through.trajectory)
    assert not check.collision_free
    assert any("wall" in other for _, other, _ in check.colliding_pairs)
