"""The grasp oracle's choice among candidate grasps (oracles.order_grasps)."""

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from w2s_drake.oracles.waypoint_oracle import COM_M, order_grasps

# A grasp from straight above: approach axis z_G pointing down.
R_DOWN = RotationMatrix.MakeXRotation(np.pi)


def _grasp(p, yaw=0.0):
    return RigidTransform(R_DOWN @ RotationMatrix.MakeZRotation(yaw), p)


def _order(candidates, p_WCom, X_WE0):
    return [i for i, _ in order_grasps(candidates, p_WCom=p_WCom, X_WE0=X_WE0)]


def test_equal_orientations_go_to_the_nearer_grasp():
    # The two walls of a U profile: same orientation, same distance from the COM.
    left, right = _grasp([0.5, 0.03, 0.05]), _grasp([0.5, -0.03, 0.05])
    com = np.array([0.5, 0.0, 0.03])
    from_left = _grasp([0.5, 0.25, 0.30])
    from_right = _grasp([0.5, -0.25, 0.30])
    assert _order([(0, left), (1, right)], com, from_left) == [0, 1]
    assert _order([(0, left), (1, right)], com, from_right) == [1, 0]
    # The choice does not depend on the candidates' order.
    assert _order([(1, right), (0, left)], com, from_left) == [0, 1]


def test_less_rotation_wins_at_equal_travel():
    com = np.array([0.5, 0.0, 0.03])
    start = _grasp([0.5, 0.0, 0.30])
    same = _grasp([0.5, 0.0, 0.05])
    turned = _grasp([0.5, 0.0, 0.05], yaw=np.pi)  # the other finger ordering
    assert _order([(1, turned), (0, same)], com, start) == [0, 1]


def test_grasps_near_the_centre_of_mass_come_first():
    com = np.array([0.5, 0.0, 0.03])
    start = _grasp([0.5, 0.20, 0.30])
    near_start_far_from_com = _grasp([0.5, 3 * COM_M, 0.05])
    at_com = _grasp([0.5, 0.0, 0.05], yaw=np.pi / 2)
    assert _order([(0, near_start_far_from_com), (1, at_com)], com, start) == [1, 0]
