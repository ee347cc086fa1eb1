"""Start poses of skill episodes: the approach start behind a grasp, the view check."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from w2s_drake.skills.start_pose import (
    APPROACH_BACKOFF,
    APPROACH_TILT,
    APPROACH_TWIST,
    X_TcpCamera,
    approach_start_pose,
    camera_sees,
    start_pose,
)

PREGRASP = 0.08


def _grasp(rpy=(np.pi, 0.3, 0.7), p=(0.5, 0.1, 0.05)):
    return RigidTransform(RollPitchYaw(*rpy), list(p))


@pytest.mark.parametrize("seed", range(5))
def test_approach_start_is_behind_the_pre_grasp_pointing_at_the_grasp(seed):
    X_WG = _grasp()
    rng = np.random.default_rng(seed)
    for _ in range(50):
        X_WE = approach_start_pose(rng, X_WG, PREGRASP)
        p_EG_W = X_WG.translation() - X_WE.translation()
        distance = np.linalg.norm(p_EG_W)
        assert PREGRASP + APPROACH_BACKOFF[0] - 1e-9 <= distance
        assert distance <= PREGRASP + APPROACH_BACKOFF[1] + 1e-9
        # The fingers (TCP z) point at the grasp point.
        z_E = X_WE.rotation().col(2)
        np.testing.assert_allclose(z_E, p_EG_W / distance, atol=1e-9)
        # The approach axis is tilted by at most APPROACH_TILT...
        tilt = np.arccos(np.clip(z_E @ X_WG.rotation().col(2), -1, 1))
        assert tilt <= APPROACH_TILT + 1e-9
        # ... and the whole hand turned by at most tilt + twist.
        turn = (X_WE.rotation().inverse() @ X_WG.rotation()).ToAngleAxis().angle()
        assert turn <= APPROACH_TILT + APPROACH_TWIST + 1e-9


def test_approach_starts_spread_over_their_ranges():
    X_WG = _grasp()
    rng = np.random.default_rng(0)
    poses = [approach_start_pose(rng, X_WG, PREGRASP) for _ in range(400)]
    z_G = X_WG.rotation().col(2)
    tilts = [np.arccos(np.clip(X.rotation().col(2) @ z_G, -1, 1)) for X in poses]
    distances = [np.linalg.norm(X.translation() - X_WG.translation()) for X in poses]
    assert max(tilts) > 0.9 * APPROACH_TILT and min(tilts) < 0.1 * APPROACH_TILT
    assert max(distances) - min(distances) > 0.9 * np.ptp(APPROACH_BACKOFF)
    # Tilted in every direction: the mean tilt direction is near zero.
    offsets = np.array([X.translation() for X in poses]) - X_WG.translation()
    sideways = offsets - np.outer(offsets @ z_G, z_G)
    assert (
        np.linalg.norm(sideways.mean(axis=0))
        < 0.2 * np.linalg.norm(sideways, axis=1).mean()
    )


def test_approach_start_is_deterministic_under_a_seed():
    X_WG = _grasp()
    a = approach_start_pose(np.random.default_rng(3), X_WG, PREGRASP)
    b = approach_start_pose(np.random.default_rng(3), X_WG, PREGRASP)
    np.testing.assert_array_equal(a.GetAsMatrix4(), b.GetAsMatrix4())


def test_camera_sees_a_point_on_its_axis_and_not_behind_or_aside():
    X_WE = RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0.4, 0.0, 0.5])
    X_WC = X_WE @ X_TcpCamera
    ahead = X_WC @ np.array([0.0, 0.0, 0.3])
    assert camera_sees(X_WE, ahead)
    assert not camera_sees(X_WE, X_WC @ np.array([0.0, 0.0, -0.3]))
    # Nearer than the depth camera's near plane (7 cm).
    assert not camera_sees(X_WE, X_WC @ np.array([0.0, 0.0, 0.05]))
    # Just inside and just outside the central 70 % of the image, along x.
    tan_x = 0.7 * 160 / 2 / (60 / np.tan(np.deg2rad(29.0)))
    assert camera_sees(X_WE, X_WC @ np.array([0.95 * tan_x * 0.3, 0.0, 0.3]))
    assert not camera_sees(X_WE, X_WC @ np.array([1.05 * tan_x * 0.3, 0.0, 0.3]))
    assert camera_sees(X_WE, X_WC @ np.array([1.05 * tan_x * 0.3, 0, 0.3]), 0.8)


def test_the_place_start_looks_at_its_target():
    rng = np.random.default_rng(0)
    p_WT = np.array([0.5, 0.1, 0.05])
    for _ in range(20):
        assert camera_sees(start_pose(rng, p_WT), p_WT, fraction=0.05)
