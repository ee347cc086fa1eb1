"""Scripted expert skills with privileged information (object geometry and poses).

Both are SkillPolicy implementations, closed loop on the measured end-effector pose:
each step moves the TCP frame E straight towards the current goal by at most a fixed
translation and rotation, which the executor turns into a 30 Hz twist.
"""

import dataclasses as dc

import numpy as np
from pydrake.math import RigidTransform

from w2s_drake.skills.skill_execution import Observation, step_towards


@dc.dataclass(frozen=True)
class OracleConfig:
    """Speeds and tolerances of the scripted experts."""

    # TCP speed, m/s, and turn rate, rad/s, at the 30 Hz skill rate.
    speed: float = 0.15
    turn_rate: float = 1.0
    rate_hz: float = 30.0
    # Reaching a waypoint: position (m) and angle (rad) tolerances.
    waypoint_tolerance: tuple[float, float] = (0.01, 0.08)
    # Reaching the final pose before acting with the gripper.
    goal_tolerance: tuple[float, float] = (0.002, 0.02)


def _reached(X_WE: RigidTransform, X_WG: RigidTransform, tol) -> bool:
    X_EG = X_WE.inverse() @ X_WG
    return (
        np.linalg.norm(X_EG.translation()) <= tol[0]
        and X_EG.rotation().ToAngleAxis().angle() <= tol[1]
    )


class WaypointOracle:
    """Follows a list of TCP waypoints in W; acts with the gripper at the last one."""

    def __init__(self, waypoints: list[RigidTransform], config: OracleConfig):
        if not waypoints:
            raise ValueError("an oracle needs at least one waypoint")
        self._waypoints = list(waypoints)
        self._config = config

    def initial_memory(self) -> int:
        return 0  # index of the current waypoint

    def act(self, obs: Observation, memory: int):
        c = self._config
        i = memory
        last = len(self._waypoints) - 1
        if i < last and _reached(obs.X_WE, self._waypoints[i], c.waypoint_tolerance):
            i += 1
        if i == last and _reached(obs.X_WE, self._waypoints[i], c.goal_tolerance):
            return RigidTransform(), 10.0, i
        a = step_towards(
            obs.X_WE,
            self._waypoints[i],
            max_translation=c.speed / c.rate_hz,
            max_rotation=c.turn_rate / c.rate_hz,
        )
        return a, -10.0, i


def grasp_waypoints(X_WG: RigidTransform, pregrasp_distance: float) -> list:
    """Pre-grasp (back along the approach axis z_G), then the grasp."""
    X_GPre = RigidTransform([0.0, 0.0, -pregrasp_distance])
    return [X_WG @ X_GPre, X_WG]


def place_waypoints(
    *,
    X_WE0: RigidTransform,
    p_WK_floor: np.ndarray,
    object_bottom_below_tcp: float,
    rim_clearance_z: float,
    release_height: float,
    min_tcp_z: float = -np.inf,
) -> list:
    """Above the container's centre (object bottom ``rim_clearance_z`` high), then down
    until the object's bottom is ``release_height`` above the container's floor, but
    the TCP no lower than ``min_tcp_z`` (the hand stays above the rim); the hand keeps
    its start orientation."""
    R = X_WE0.rotation()
    above = np.array(p_WK_floor, float).copy()
    above[2] = rim_clearance_z + object_bottom_below_tcp
    down = np.array(p_WK_floor, float).copy()
    down[2] = max(down[2] + release_height + object_bottom_below_tcp, min_tcp_z)
    return [RigidTransform(R, above), RigidTransform(R, down)]


# Grasp choice: the grasp of least cost, where 2 cm farther from the centre of mass
# costs as much as 1 rad more rotation or 10 cm more travel from the start.
COM_M = 0.02
TRAVEL_M = 0.10


def order_grasps(
    candidates: list[tuple[int, RigidTransform]],
    *,
    p_WCom: np.ndarray,
    X_WE0: RigidTransform,
) -> list[tuple[int, RigidTransform]]:
    """The grasp oracle's preference order over candidate grasps (index, X_WG).

    The cost adds the grasp's distance from the centre of mass (an off-centre grasp
    lets the object pivot and slip when lifted), its rotation from the start pose
    X_WE0 and its travel from it. The cost is continuous in the scene, so nearby
    scenes get nearby grasps, which is what behaviour cloning needs: with the former
    rule (2 cm bands of distance from the centre of mass, then rotation alone) two
    grasps of the same orientation, e.g. on the two walls of a U profile, tied, the
    choice between them was arbitrary, and a policy cloned from such demos learns
    their average, which grasps nothing.
    """
    p_WE0 = X_WE0.translation()
    R_E0W = X_WE0.rotation().inverse()

    def cost(candidate):
        X_WG = candidate[1]
        p_WG = X_WG.translation()
        off_centre = float(np.linalg.norm(p_WG - p_WCom)) / COM_M
        turn = (R_E0W @ X_WG.rotation()).ToAngleAxis().angle()
        travel = float(np.linalg.norm(p_WG - p_WE0)) / TRAVEL_M
        return off_centre + turn + travel

    return sorted(candidates, key=cost)
