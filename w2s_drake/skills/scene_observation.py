"""The scene observation: what the robot knows of a scene before it chooses where to
start, the same in the affordance rollouts and at deployment.

The procedure: the wrist camera looks at the skill's target (the object to grasp, or
the container) from ``views`` configurations around it, on the robot's side, at
``distance_m`` and ``elevation_deg``, spread over ``azimuth_spread_deg``. A view whose
configuration IK cannot reach, that would bring the arm within the margin of the
scene, or from which the target is hidden, moves further round and up (``retries``
times, seeded). Each view's segmented clouds are the station's wrist perception
(noisy as in every episode: depth, extrinsics, segmentation), in the world frame;
the views' target and obstacle clouds are fused by farthest point sampling to fixed
sizes. The table is left out (a known plane at z = 0).

Where the views aim: at the target's centre as the scene gives it. At deployment this
is where a coarse estimate of the target's position (a detection in an overview
image) enters; the observation itself is only what the camera sees.
"""

import dataclasses as dc

import numpy as np

from w2s_drake.perception.point_cloud import farthest_point_sample
from w2s_drake.skills.kinematic_view import KinematicView
from w2s_drake.skills.start_pose import X_TcpCamera
from w2s_drake.station.station import look_at


class TargetNotVisibleError(RuntimeError):
    """No observation view saw the target."""


@dc.dataclass
class ObservationConfig:
    """The observation views and the fused cloud sizes."""

    # Wrist-camera views fused into one observation.
    views: int = 3
    # Camera distance from the target centre, m; elevation of the views above its
    # horizontal plane, deg; the views' azimuths spread over this many degrees
    # about the direction from the target back to the robot.
    distance_m: float = 0.5
    elevation_deg: float = 50.0
    azimuth_spread_deg: float = 60.0
    # Tries per view before it is given up.
    retries: int = 8
    # Fused cloud sizes, points.
    target_points: int = 512
    obstacle_points: int = 1024

    def __post_init__(self):
        if self.views < 1 or self.retries < 1:
            raise ValueError("ObservationConfig.views and .retries: must be >= 1")
        if not 0.1 <= self.distance_m <= 1.5:
            raise ValueError(
                f"ObservationConfig.distance_m: {self.distance_m} is not in [0.1, 1.5]"
            )
        if not 0 < self.elevation_deg < 90:
            raise ValueError("ObservationConfig.elevation_deg: must be in (0, 90)")
        if self.target_points < 1 or self.obstacle_points < 1:
            raise ValueError("ObservationConfig cloud sizes: must be >= 1")


@dc.dataclass
class SceneObservation:
    """The fused clouds of a scene observation, world frame, metres."""

    # (target_points, 3) float32.
    target_W: np.ndarray
    # (obstacle_points, 3) float32, or (0, 3) when no obstacle was seen.
    obstacles_W: np.ndarray
    # (V, 7): the configurations of the views that saw the target, rad.
    q_views: np.ndarray
    # Pixels seen of the target and of obstacles, all views together.
    target_raw_count: int
    obstacle_raw_count: int


def _view_configuration(view: KinematicView, rng, azimuth, elevation, config):
    """A reachable, clear configuration looking at the target from (azimuth,
    elevation), tried further round and up when blocked; None if none is."""
    for attempt in range(config.retries):
        az = azimuth + (rng.uniform(-0.5, 0.5) if attempt else 0.0)
        el = min(np.deg2rad(85), elevation + 0.15 * attempt * rng.uniform(0.5, 1.0))
        direction = np.array(
            [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]
        )
        X_WC = look_at(view.p_WT + config.distance_m * direction, view.p_WT)
        q = view.ik(X_WC @ X_TcpCamera.inverse())
        if q is None or not view.collision_free(q) or view.target_pixels(q) == 0:
            continue
        return q
    return None


def observe_scene(
    view: KinematicView, *, seed: int, config: ObservationConfig | None = None
) -> SceneObservation:
    """Observes the scene in ``view`` (see the module docstring).

    Raises:
        TargetNotVisibleError: no view saw the target; says how many were tried.
    """
    config = config or ObservationConfig()
    rng = np.random.default_rng([seed, 0x0B5E])
    bearing = np.arctan2(view.p_WT[1], view.p_WT[0]) + np.pi
    half = np.deg2rad(config.azimuth_spread_deg) / 2
    azimuths = bearing + (
        np.linspace(-half, half, config.views) if config.views > 1 else [0.0]
    )
    elevation = np.deg2rad(config.elevation_deg)
    targets, obstacles, qs = [], [], []
    raw_target = raw_obstacles = 0
    for frame, azimuth in enumerate(azimuths):
        q = _view_configuration(view, rng, azimuth, elevation, config)
        if q is None:
            continue
        clouds = view.clouds(q, seed=seed, frame=frame)
        if clouds.target_W.empty:
            continue  # the label image saw it, the noisy perception did not
        qs.append(q)
        targets.append(clouds.target_W.points)
        raw_target += clouds.target_W.raw_count
        if not clouds.obstacles_W.empty:
            obstacles.append(clouds.obstacles_W.points)
            raw_obstacles += clouds.obstacles_W.raw_count
    if not qs:
        raise TargetNotVisibleError(
            f"no observation view saw the target at {np.round(view.p_WT, 3).tolist()}"
            f" ({config.views} views x {config.retries} tries: unreachable, in "
            "collision or occluded)"
        )

    def fuse(clouds: list[np.ndarray], n: int) -> np.ndarray:
        if not clouds:
            return np.zeros((0, 3), np.float32)
        points = np.concatenate(clouds)
        return points[farthest_point_sample(points, n, rng=rng)].astype(np.float32)

    return SceneObservation(
        target_W=fuse(targets, config.target_points),
        obstacles_W=fuse(obstacles, config.obstacle_points),
        q_views=np.array(qs),
        target_raw_count=int(raw_target),
        obstacle_raw_count=int(raw_obstacles),
    )
