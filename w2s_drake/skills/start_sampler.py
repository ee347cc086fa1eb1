"""Start configurations for a skill in a scene (shared by the affordance rollouts, the
start optimiser's initialisation and the naive baseline).

A start is the 7 arm joint angles q such that

- the robot is collision-free in the scene with a margin: the planner's own checker
  (planning.PandaCollisionChecker, Drake's SceneGraphCollisionChecker) at clearance
  ``margin_m``, so every start is also a valid goal for the reach;
- the wrist camera points at the skill's target (the object to grasp, or the
  container when placing): the target's centre lies within a cone about the
  camera's optical axis, at a distance from the camera the skill works from;
- the camera actually sees the target: at least ``min_target_pixels`` target pixels
  in the wrist label image rendered from q (other objects occlude it);
- q is inside the joint limits by ``limit_margin_rad`` (the skill needs room).

Where the skill works from (``StartDomain``) is measured from its demonstrations
(the camera-to-target distance, the target's angle off the optical axis and the
camera's elevation above the target at each demo's first step), not set by hand.
Samples are drawn across that domain and beyond it (``beyond``), since the
affordance model must also learn where the skill stops working: the camera's azimuth
about the target is uniform, its elevation uniform over the demos' range widened
(never below ``min_elevation_rad``). IK (Drake's InverseKinematics) turns each drawn
camera pose into q, and the checks above run on the q it returns, so a sample's
recorded distance and angle are those of the real configuration.

``looking_away=True`` draws the camera-away negatives: collision-free starts from
which the target is out of the image (no target pixel).
"""

import dataclasses as dc
import json
from collections import Counter
from collections.abc import Iterable
from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix

from w2s_drake.datasets.episode import TASKS, EpisodeRecord
from w2s_drake.fileio import atomic_write_json
from w2s_drake.planning.collision_checker import HandAttachment
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.kinematic_view import KinematicView
from w2s_drake.skills.start_pose import X_TcpCamera

START_DOMAIN = "start_domain.json"
# Demo-start statistics: the central 90 % of distances, the 95th percentile angle.
DISTANCE_QUANTILES = (0.05, 0.95)
ANGLE_QUANTILE = 0.95


class NoStartError(RuntimeError):
    """No start satisfying the constraints was found in the scene."""


@dc.dataclass
class StartDomain:
    """Where a skill's demonstrations start, seen from its wrist camera."""

    task: str
    # Camera-to-target-centre distance at the first step, m: [low, high] quantiles.
    distance_m: list[float]
    # The target centre's angle off the camera's optical axis, rad (a quantile).
    view_angle_rad: float
    # The camera's elevation above the target centre's horizontal plane, rad:
    # [low, high] quantiles (where the demos look from).
    elevation_rad: list[float] = dc.field(default_factory=lambda: [-0.2, 1.5])
    # Demonstrations measured, and where they came from.
    episodes: int = 0
    source: str = ""

    def __post_init__(self):
        if self.task not in TASKS:
            raise ValueError(f"StartDomain.task: {self.task!r} is not one of {TASKS}")
        lo, hi = self.distance_m
        if not 0 < lo <= hi:
            raise ValueError(
                f"StartDomain.distance_m: need 0 < low <= high, got {lo, hi}"
            )
        lo, hi = self.elevation_rad
        if not -np.pi / 2 <= lo <= hi <= np.pi / 2:
            raise ValueError(
                f"StartDomain.elevation_rad: need -pi/2 <= low <= high <= pi/2, got "
                f"{lo, hi}"
            )
        if not 0 <= self.view_angle_rad < np.pi / 2:
            raise ValueError(
                f"StartDomain.view_angle_rad: need [0, pi/2), got {self.view_angle_rad}"
            )

    @classmethod
    def from_records(
        cls, records: Iterable[EpisodeRecord], *, source: str = ""
    ) -> "StartDomain":
        """Measures the domain from demonstrations: each record's first step with a
        target in view (its cloud in E_t, expressed in the camera frame)."""
        tasks, distances, angles, elevations = set(), [], [], []
        X_CameraTcp = X_TcpCamera.inverse()
        p_TcpCamera = X_TcpCamera.translation()
        for record in records:
            seen = np.flatnonzero(record.target_raw_count > 0)
            if not len(seen):
                continue
            tasks.add(record.spec.task)
            p_ET = record.target_cloud_E[seen[0]].astype(float).mean(axis=0)
            p_CT = X_CameraTcp @ p_ET
            distances.append(float(np.linalg.norm(p_CT)))
            angles.append(float(np.arctan2(np.linalg.norm(p_CT[:2]), p_CT[2])))
            # The camera seen from the target, in the world: p_WC - p_WT.
            R_WE = record.X_WE[seen[0], :3, :3]
            p_TC_W = R_WE @ (p_TcpCamera - p_ET)
            elevations.append(float(np.arcsin(p_TC_W[2] / np.linalg.norm(p_TC_W))))
        if len(tasks) != 1:
            raise ValueError(
                "StartDomain.from_records: need demos of one task with a target in "
                f"view, got tasks {sorted(tasks)} from {len(distances)} usable demos"
            )
        return cls(
            task=tasks.pop(),
            distance_m=[float(np.quantile(distances, q)) for q in DISTANCE_QUANTILES],
            view_angle_rad=float(np.quantile(angles, ANGLE_QUANTILE)),
            elevation_rad=[
                float(np.quantile(elevations, q)) for q in DISTANCE_QUANTILES
            ],
            episodes=len(distances),
            source=source,
        )

    def save(self, path: Path) -> None:
        atomic_write_json(Path(path), dc.asdict(self))

    @classmethod
    def load(cls, path: Path) -> "StartDomain":
        """Reads start_domain.json (a skill checkpoint directory holds one)."""
        path = Path(path)
        if path.is_dir():
            path = path / START_DOMAIN
        if not path.is_file():
            raise FileNotFoundError(
                f"{path} does not exist: measure the skill's start domain from its "
                "demos (StartDomain.from_records, scripts/tools/start_domain.py)"
            )
        try:
            return cls(**json.loads(path.read_text()))
        except (json.JSONDecodeError, TypeError) as e:
            raise ValueError(f"{path}: not a start domain ({e})") from None


@dc.dataclass
class StartSamplerConfig:
    """How starts are drawn and checked."""

    # Robot-environment clearance of a start, m (the planner's clearance).
    margin_m: float = 0.02
    # Draw distances and view angles beyond the domain: the distance range grows by
    # this fraction of its width (at least 5 cm) on each side, the cone's angle by
    # this fraction of itself.
    beyond: float = 0.5
    # Target pixels the wrist label image must show (160x120 image).
    min_target_pixels: int = 40
    # Lowest camera elevation above the target's horizontal plane, rad.
    min_elevation_rad: float = np.deg2rad(-10.0)
    # Joint-limit margin of a start, rad.
    limit_margin_rad: float = 0.1
    # Attempts (drawn camera poses) per requested start before giving up.
    max_tries_per_start: int = 60

    def __post_init__(self):
        for name in ("margin_m", "beyond", "limit_margin_rad"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"StartSamplerConfig.{name}: must be >= 0")
        if self.min_target_pixels < 1:
            raise ValueError("StartSamplerConfig.min_target_pixels: must be >= 1")
        if self.max_tries_per_start < 1:
            raise ValueError("StartSamplerConfig.max_tries_per_start: must be >= 1")


@dc.dataclass
class StartSample:
    """One accepted start and what was measured there."""

    q: np.ndarray
    # Camera-to-target-centre distance (m) and angle off the optical axis (rad).
    distance_m: float
    view_angle_rad: float
    # Target pixels in the wrist label image from q.
    target_pixels: int
    looking_away: bool = False


@dc.dataclass
class SamplingReport:
    """What a call to StartSampler.sample tried and why candidates were rejected."""

    requested: int = 0
    accepted: int = 0
    tries: int = 0
    rejections: Counter = dc.field(default_factory=Counter)

    @property
    def acceptance_rate(self) -> float:
        return self.accepted / self.tries if self.tries else 0.0

    def summary(self) -> str:
        reasons = ", ".join(f"{k} {v}" for k, v in self.rejections.most_common())
        return (
            f"{self.accepted}/{self.requested} starts from {self.tries} tries "
            f"({100 * self.acceptance_rate:.1f} % accepted; rejected: {reasons or '-'})"
        )


class StartSampler:
    """Draws start configurations for one skill in one scene.

    The checks run in a KinematicView of the scene (the planner's collision checker
    at margin_m, IK, the wrist camera's label image), built once. ``held`` (place):
    the held object in the hand at every start (a planning.HandAttachment), so a
    start keeps the margin with the held object too, and the held object's
    occlusion of the container counts.
    """

    def __init__(
        self,
        *,
        scene: sp.SceneSpec,
        domain: StartDomain,
        config: StartSamplerConfig | None = None,
        held: HandAttachment | None = None,
    ):
        if domain.task != scene.task:
            raise ValueError(
                f"the start domain is for the {domain.task} skill, the scene for "
                f"{scene.task}"
            )
        self.scene, self.domain = scene, domain
        self.config = config or StartSamplerConfig()
        #: The kinematic scene the checks run in (shared with the scene observation).
        self.view = KinematicView(scene=scene, margin_m=self.config.margin_m, held=held)

    # --- the checks ---------------------------------------------------------------
    def _in_limits(self, q: np.ndarray) -> bool:
        m = self.config.limit_margin_rad
        return bool(np.all(q > panda.Q_LOWER + m) and np.all(q < panda.Q_UPPER - m))

    # --- drawing ------------------------------------------------------------------
    def _ranges(self, looking_away: bool) -> dict[str, tuple[float, float]]:
        """The widened domain: distance (m), angle off the axis and elevation (rad)."""
        beyond = self.config.beyond
        lo, hi = self.domain.distance_m
        pad = beyond * max(hi - lo, 0.05)
        lo_el, hi_el = self.domain.elevation_rad
        pad_el = beyond * max(hi_el - lo_el, 0.2)
        ranges = {
            "distance": (max(0.05, lo - pad), hi + pad),
            "elevation": (
                max(self.config.min_elevation_rad, lo_el - pad_el),
                min(np.pi / 2, hi_el + pad_el),
            ),
            "angle": (0.0, self.domain.view_angle_rad * (1 + beyond)),
        }
        if looking_away:
            camera = self.view.station.config.wrist_camera
            half_fov = np.arctan(
                np.hypot(camera.width, camera.height) / 2 / camera.focal_x()
            )
            ranges["angle"] = (half_fov + 0.1, half_fov + 0.9)
        return ranges

    def _camera_pose(self, rng, ranges) -> RigidTransform:
        """X_WC: the camera at a random azimuth and elevation around the target, at
        a random distance, its optical axis off the target by a random angle, rolled
        at random."""
        azimuth, elevation = (
            rng.uniform(-np.pi, np.pi),
            rng.uniform(*ranges["elevation"]),
        )
        u = np.array(
            [
                np.cos(elevation) * np.cos(azimuth),
                np.cos(elevation) * np.sin(azimuth),
                np.sin(elevation),
            ]
        )
        distance, angles = ranges["distance"], ranges["angle"]
        p_WC = self.view.p_WT + rng.uniform(*distance) * u
        z = -u
        x = np.cross(z, [0.0, 0.0, 1.0])
        x = x / np.linalg.norm(x) if np.linalg.norm(x) > 1e-6 else np.array([1.0, 0, 0])
        R_WC = RotationMatrix(np.column_stack([x, np.cross(z, x), z]))
        # Tilt the axis off the target about a random axis across it, then roll.
        phi = rng.uniform(0, 2 * np.pi)
        axis = R_WC @ np.array([np.cos(phi), np.sin(phi), 0.0])
        R_WC = RotationMatrix(AngleAxis(rng.uniform(*angles), axis)) @ R_WC
        R_WC = R_WC @ RotationMatrix.MakeZRotation(rng.uniform(-np.pi, np.pi))
        return RigidTransform(R_WC, p_WC)

    def _try(self, rng, ranges, looking_away) -> tuple[str, StartSample | None]:
        X_WE = self._camera_pose(rng, ranges) @ X_TcpCamera.inverse()
        if X_WE.translation()[2] < 0.02:
            return "TCP below the table", None
        q = self.view.ik(X_WE)
        if q is None:
            return "unreachable (IK)", None
        return self._check(q, ranges, looking_away, after_ik=True)

    def _check(
        self, q, ranges, looking_away, *, after_ik: bool
    ) -> tuple[str, StartSample | None]:
        if not self._in_limits(q):
            return "near a joint limit", None
        if not self.view.collision_free(q):
            return "in collision (margin)", None
        d, angle = self.view.view_of_target(q)
        pixels = self.view.target_pixels(q)
        if looking_away:
            if pixels:
                return "target in view", None
        elif angle > ranges["angle"][1] or not (
            ranges["distance"][0] <= d <= ranges["distance"][1]
        ):
            return "off the domain after IK" if after_ik else "off the domain", None
        elif pixels < self.config.min_target_pixels:
            return "target occluded or too small", None
        return "", StartSample(q, d, angle, pixels, looking_away)

    def check(
        self, q: np.ndarray, *, looking_away: bool = False
    ) -> tuple[str, StartSample | None]:
        """The checks of a drawn start, on a configuration from elsewhere (the
        generative baseline's): ("", the StartSample) if q passes them, else the
        rejection reason and None."""
        q = np.asarray(q, float).reshape(-1)
        if q.shape != (7,) or not np.all(np.isfinite(q)):
            raise ValueError(f"StartSampler.check: need 7 finite joint angles, got {q}")
        return self._check(q, self._ranges(looking_away), looking_away, after_ik=False)

    def sample(
        self, rng: np.random.Generator, n: int, *, looking_away: bool = False
    ) -> tuple[list[StartSample], SamplingReport]:
        """Up to n starts; the report says how many tries it took and why the rest
        were rejected. Raises NoStartError if not one start was found."""
        if n < 1:
            raise ValueError(f"n: must be >= 1, got {n}")
        ranges = self._ranges(looking_away)
        report = SamplingReport(requested=n)
        out: list[StartSample] = []
        while len(out) < n and report.tries < n * self.config.max_tries_per_start:
            report.tries += 1
            reason, sample = self._try(rng, ranges, looking_away)
            if sample is None:
                report.rejections[reason] += 1
            else:
                out.append(sample)
        report.accepted = len(out)
        if not out:
            raise NoStartError(
                f"no start in the env type {self.scene.env_type} scene (seed "
                f"{self.scene.seed}): " + report.summary()
            )
        return out, report
