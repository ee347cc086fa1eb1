import numpy as np
import pytest

from w2s_drake.planning.motion_check import check_trajectory
from w2s_drake.planning.time_parameterisation import (
    TimePath,
    TimeSegments,
    TimeSpline,
    TimeWithKto,
)
from w2s_drake.robot.panda import A_MAX, Q_HOME, V_MAX

PATH = np.array(
    [
        Q_HOME,
        Q_HOME + np.array([0.6, 0.2, 0.0, 0.3, 0.0, -0.2, 0.4]),
        Q_HOME + np.array([1.0, 0.5, 0.2, 0.5, 0.1, 0.1, -0.3]),
    ]
)


def _samples(trajectory, n=400):
    t = np.linspace(trajectory.start_time(), trajectory.end_time(), n)
    q = np.array([trajectory.value(ti).ravel() for ti in t])
    v = np.array([trajectory.EvalDerivative(ti, 1).ravel() for ti in t])
    a = np.array([trajectory.EvalDerivative(ti, 2).ravel() for ti in t])
    return q, v, a


def _assert_within_limits(timed, v_scale=1.0, tol=1.02):
    q, v, a = _samples(timed.trajectory)
    np.testing.assert_allclose(q[0], PATH[0], atol=1e-6)
    np.testing.assert_allclose(q[-1], PATH[-1], atol=1e-6)
    assert np.all(np.abs(v) <= tol * v_scale * V_MAX)
    # Toppra's accelerations hold at its grid points; allow some slack in between.
    assert np.all(np.abs(a) <= 1.1 * A_MAX)
    np.testing.assert_allclose(v[0], 0.0, atol=1e-6)
    np.testing.assert_allclose(v[-1], 0.0, atol=1e-3)
    return v


def test_segments_follow_the_path_and_stop_at_waypoints():
    timed = TimeSegments(PATH)
    assert timed.method == "segments" and timed.duration > 0
    _assert_within_limits(timed)
    # At the middle waypoint the arm is at rest (each segment is rest to rest).
    t_mid = timed.trajectory.get_segment_times()[1]
    np.testing.assert_allclose(
        timed.trajectory.value(t_mid).ravel(), PATH[1], atol=1e-6
    )
    np.testing.assert_allclose(
        timed.trajectory.EvalDerivative(t_mid, 1).ravel(), 0, atol=1e-3
    )


def test_velocity_scale_slows_down():
    fast, slow = TimeSegments(PATH), TimeSegments(PATH, velocity_scale=0.5)
    assert slow.duration > 1.3 * fast.duration
    _assert_within_limits(slow, v_scale=0.5)


def test_spline_is_faster_than_stopping():
    spline = TimeSpline(PATH)
    assert spline.method == "spline"
    _assert_within_limits(spline)
    assert spline.duration < TimeSegments(PATH).duration


def test_kto_times_the_path_within_limits():
    timed = TimeWithKto(PATH)
    assert timed.method == "kto"
    _assert_within_limits(timed, tol=1.05)


def test_time_path_accepts_smoothing_only_when_free(wall_checker, q_left, q_right):
    # A path that hugs the wall: left of it, over its top, right of it.
    over = 0.5 * (q_left + q_right) + np.array([0.0, -0.6, 0.0, 0.6, 0.0, -0.2, 0.0])
    path = np.array([q_left, over, q_right])
    free = wall_checker.check_edges(path[:-1], path[1:]).all()
    for smoothing in ("none", "spline", "kto"):
        timed = TimePath(path, checker=wall_checker, smoothing=smoothing)
        if smoothing == "none":
            assert timed.method == "segments"
        # Whatever was chosen passes the dense check when the path itself is free.
        if free:
            assert check_trajectory(
                checker=wall_checker, trajectory=timed.trajectory
            ).collision_free


def test_single_point_path_is_rejected():
    with pytest.raises(ValueError, match="2 waypoints"):
        TimeSegments(PATH[:1])


@pytest.mark.parametrize(
    "dense_free, expected", [(True, "spline"), (False, "segments")]
)
def test_smoothed_path_needs_the_dense_check(
    monkeypatch, wall_checker, dense_free, expected
):
    import w2s_drake.planning.time_parameterisation as tp
    from w2s_drake.planning.motion_check import MotionCheck

    calls = []

    def fake_check(*, checker, trajectory):
        calls.append(trajectory)
        return MotionCheck(collision_free=dense_free, num_checked=1)

    monkeypatch.setattr(tp, "check_trajectory", fake_check)
    timed = TimePath(PATH, checker=wall_checker, smoothing="spline")
    assert timed.method == expected and len(calls) == 1
