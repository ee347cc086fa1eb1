"""Start poses of skill episodes: where the TCP starts, close to the target with the
wrist camera on it (DESIGN §5). The grasp start is tied to the grasp the oracle will
take (approach_start_pose); the place start only looks at the container (start_pose).
"""

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from w2s_drake.robot import panda
from w2s_drake.station.station import StationConfig

# Start poses: TCP distance from the target (m), elevation of the view (rad).
START_DISTANCE = (0.15, 0.40)
START_ELEVATION = (np.deg2rad(35), np.deg2rad(80))
# Grasp starts (approach_start_pose): how far behind the pre-grasp the TCP starts
# along the approach axis (m), and the largest tilt of that axis about the grasp
# point and twist about it (rad).
APPROACH_BACKOFF = (0.04, 0.20)
APPROACH_TILT = np.deg2rad(25.0)
APPROACH_TWIST = np.deg2rad(20.0)
# The target's centre must lie in this central fraction of the wrist image.
VIEW_FRACTION = 0.7
# Camera pose in the TCP frame.
X_TcpCamera = panda.X_HandTcp.inverse() @ panda.X_HandCamera


def start_pose(rng: np.random.Generator, p_WTarget: np.ndarray) -> RigidTransform:
    """A TCP pose 15-40 cm from the target with the wrist camera looking at it."""
    d = rng.uniform(*START_DISTANCE)
    elevation = rng.uniform(*START_ELEVATION)
    # Viewed from the robot's side of the target: bearing of the camera around it.
    bearing_target = np.arctan2(p_WTarget[1], p_WTarget[0])
    azimuth = bearing_target + np.pi + rng.uniform(-0.9, 0.9)
    direction = np.array(
        [
            np.cos(elevation) * np.cos(azimuth),
            np.cos(elevation) * np.sin(azimuth),
            np.sin(elevation),
        ]
    )
    p_WC = p_WTarget + d * direction
    # Camera z towards the target; camera x horizontal, with a random roll.
    z = -direction
    x = np.cross(z, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R_WC = RotationMatrix(np.column_stack([x, y, z])) @ RotationMatrix(
        RollPitchYaw(0, 0, rng.uniform(-0.5, 0.5))
    )
    X_WC = RigidTransform(R_WC, p_WC)
    return X_WC @ X_TcpCamera.inverse()


def approach_start_pose(
    rng: np.random.Generator, X_WG: RigidTransform, pregrasp_distance: float
) -> RigidTransform:
    """A TCP start pose behind the pre-grasp of grasp X_WG: on its approach axis z_G
    tilted by up to APPROACH_TILT about the grasp point, APPROACH_BACKOFF behind the
    pre-grasp, the hand twisted about that axis by up to APPROACH_TWIST.

    Why near the chosen grasp: from a start that merely looks at the target, the
    oracle first turns towards its grasp's pre-grasp, rotation-limited, while moving
    sideways, and a policy cloned from such demos cannot tell which grasp it heads
    for (docs/skills.md, "How the grasp skill reached the bar"). From here the path is
    mostly forward, and the fingers point at the grasp, so the camera sees it.
    """
    z = X_WG.rotation().col(2)
    # A unit vector perpendicular to the approach axis, uniform in angle.
    u = np.cross(z, rng.normal(size=3))
    u /= np.linalg.norm(u)
    R_tilt = RotationMatrix(AngleAxis(rng.uniform(0.0, APPROACH_TILT), u))
    d = R_tilt @ z
    R_twist = RotationMatrix(AngleAxis(rng.uniform(-APPROACH_TWIST, APPROACH_TWIST), d))
    back = pregrasp_distance + rng.uniform(*APPROACH_BACKOFF)
    return RigidTransform(
        R_twist @ R_tilt @ X_WG.rotation(), X_WG.translation() - back * d
    )


def camera_sees(X_WE: RigidTransform, p_WT: np.ndarray, fraction=VIEW_FRACTION):
    """True if point p_WT is in front of the wrist camera of a TCP at X_WE, beyond
    its near depth, and within the central ``fraction`` of its image.

    A field-of-view test on a pose, before any IK: nothing occludes here. The
    oracles use it to pre-filter start poses cheaply (their episodes' success is
    then judged in physics); where occlusion matters, the label image rendered
    from the configuration counts the visible target pixels
    (KinematicView.target_pixels, as the start sampler checks every start;
    w2s_drake.api.target_visibility)."""
    camera = StationConfig().wrist_camera
    p_CT = (X_WE @ X_TcpCamera).inverse() @ np.asarray(p_WT, float)
    if p_CT[2] < camera.z_near:
        return False
    tan_x = camera.width / 2 / camera.focal_x()
    tan_y = camera.height / 2 / camera.focal_y()
    return bool(
        abs(p_CT[0] / p_CT[2]) <= fraction * tan_x
        and abs(p_CT[1] / p_CT[2]) <= fraction * tan_y
    )
