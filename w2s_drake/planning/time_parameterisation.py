"""Timing a joint-space path within the Panda's velocity and acceleration limits.

Drake's Toppra finds the time-optimal parameterisation s(t) of a geometric path under
joint velocity and acceleration limits. Two geometric paths are offered:

- segments: the checked straight segments themselves, each timed from rest to rest,
  so the executed path is exactly the path the planner checked;
- spline: a shape-preserving cubic through the waypoints (no stop at each waypoint),
  kept only if its geometric path is certified collision free
  (motion_check.check_trajectory), else the segments are used;
- kto: Drake's KinematicTrajectoryOptimization seeded with the path (it times the
  path itself), under the same acceptance test, falling back to spline then segments.

Toppra requires the path to have one row per plant position, so it runs on a Panda-only
plant (7 arm joints + 2 fingers, the fingers held still); the timing s(t) is then
applied to the 7-row arm path.
"""

from __future__ import annotations

import dataclasses as dc
import functools

import numpy as np
from pydrake.multibody.optimization import CalcGridPointsOptions, Toppra
from pydrake.multibody.plant import MultibodyPlant
from pydrake.planning import KinematicTrajectoryOptimization
from pydrake.solvers import Solve
from pydrake.trajectories import (
    BsplineTrajectory,
    CompositeTrajectory,
    PathParameterizedTrajectory,
    PiecewisePolynomial,
    Trajectory,
)

from w2s_drake.planning.collision_checker import PandaCollisionChecker
from w2s_drake.planning.motion_check import check_trajectory
from w2s_drake.robot.panda import (
    A_MAX,
    FINGER_JOINTS,
    Q_LOWER,
    Q_UPPER,
    V_MAX,
    AddPanda,
    arm_joint_indices,
)

# Finger velocity / acceleration bounds for Toppra (the fingers stay put), m/s, m/s^2.
_FINGER_V, _FINGER_A = 0.2, 1.0


@dc.dataclass
class TimedTrajectory:
    """A timed arm trajectory q(t) (7 rows, rad; derivatives available)."""

    trajectory: Trajectory
    # "segments", "spline" or "kto": which geometric path was timed.
    method: str

    @property
    def duration(self) -> float:
        """Seconds from start to end."""
        return self.trajectory.end_time() - self.trajectory.start_time()


@functools.cache
def _toppra_plant() -> tuple[MultibodyPlant, np.ndarray, np.ndarray]:
    """A Panda-only plant (no scene) and its arm / finger position indices."""
    plant = MultibodyPlant(0.0)
    model = AddPanda(plant=plant)
    plant.Finalize()
    arm = arm_joint_indices(plant, model.instance)
    fingers = np.array(
        [
            plant.GetJointByName(n, model.instance).position_start()
            for n in FINGER_JOINTS
        ]
    )
    return plant, arm, fingers


def _lift(Q: np.ndarray) -> np.ndarray:
    """(K, 7) arm waypoints -> (K, nq) Panda-plant positions (fingers at 0)."""
    plant, arm, _ = _toppra_plant()
    out = np.zeros((len(Q), plant.num_positions()))
    out[:, arm] = Q
    return out


def ToppraTimeScaling(
    *, path: Trajectory, velocity_scale: float = 1.0, acceleration_scale: float = 1.0
) -> PiecewisePolynomial:
    """Time-optimal s(t) for a Panda-plant path (nq rows), from rest to rest.

    Raises:
        RuntimeError: Toppra found no feasible parameterisation.
    """
    plant, arm, fingers = _toppra_plant()
    v = np.empty(plant.num_positions())
    a = np.empty(plant.num_positions())
    v[arm], a[arm] = velocity_scale * V_MAX, acceleration_scale * A_MAX
    v[fingers], a[fingers] = _FINGER_V, _FINGER_A
    gridpoints = Toppra.CalcGridPoints(path, CalcGridPointsOptions())
    toppra = Toppra(path, plant, gridpoints)
    toppra.AddJointVelocityLimit(-v, v)
    toppra.AddJointAccelerationLimit(-a, a)
    s = toppra.SolvePathParameterization()
    if s is None:
        raise RuntimeError("Toppra found no feasible time parameterisation")
    return s


def TimeSegments(
    path: np.ndarray, *, velocity_scale: float = 1.0, acceleration_scale: float = 1.0
) -> TimedTrajectory:
    """Times each straight segment of ``path`` (K, 7) from rest to rest."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        raise ValueError(f"a path needs at least 2 waypoints, got {len(path)}")
    segments, t0 = [], 0.0
    for k in range(len(path) - 1):
        ends = path[k : k + 2]
        if np.allclose(ends[0], ends[1]):
            continue
        s = ToppraTimeScaling(
            path=PiecewisePolynomial.FirstOrderHold([0.0, 1.0], _lift(ends).T),
            velocity_scale=velocity_scale,
            acceleration_scale=acceleration_scale,
        )
        s.shiftRight(t0)
        arm_path = PiecewisePolynomial.FirstOrderHold([0.0, 1.0], ends.T)
        segments.append(PathParameterizedTrajectory(arm_path, s))
        t0 = s.end_time()
    if not segments:  # Start == goal: stand still for an instant.
        hold = PiecewisePolynomial.ZeroOrderHold([0.0, 1e-3], path[[0, 0]].T)
        return TimedTrajectory(trajectory=hold, method="segments")
    return TimedTrajectory(trajectory=CompositeTrajectory(segments), method="segments")


def TimeSpline(
    path: np.ndarray, *, velocity_scale: float = 1.0, acceleration_scale: float = 1.0
) -> TimedTrajectory:
    """Times a shape-preserving cubic through ``path``'s waypoints (not checked)."""
    path = np.asarray(path, dtype=float)
    chord = np.linalg.norm(np.diff(path, axis=0), axis=1)
    breaks = np.concatenate([[0.0], np.cumsum(chord)])
    lifted = PiecewisePolynomial.CubicShapePreserving(
        breaks, _lift(path).T, zero_end_point_derivatives=True
    )
    s = ToppraTimeScaling(
        path=lifted,
        velocity_scale=velocity_scale,
        acceleration_scale=acceleration_scale,
    )
    arm_path = PiecewisePolynomial.CubicShapePreserving(
        breaks, path.T, zero_end_point_derivatives=True
    )
    return TimedTrajectory(
        trajectory=PathParameterizedTrajectory(arm_path, s), method="spline"
    )


def TimePath(
    path: np.ndarray,
    *,
    checker: PandaCollisionChecker,
    smoothing: str,
    velocity_scale: float = 1.0,
    acceleration_scale: float = 1.0,
) -> TimedTrajectory:
    """Times a collision-free path, smoothing it when the smooth path is also free.

    Args:
        path: (K, 7) waypoints whose straight segments the checker has passed.
        smoothing: "none", "spline" or "kto" (PlannerConfig.smoothing).
    """
    scales = dict(velocity_scale=velocity_scale, acceleration_scale=acceleration_scale)
    path = np.asarray(path, dtype=float)
    makers = []
    if len(path) > 2 and smoothing == "kto":
        makers.append(TimeWithKto)
    if len(path) > 2 and smoothing in ("kto", "spline"):
        makers.append(TimeSpline)
    for make in makers:
        try:
            candidate = make(path, **scales)
        except RuntimeError:  # The smoother found nothing: try the next one.
            continue
        # A smoothed path leaves the certified segments: accept it only when its
        # geometric path is certified too.
        if check_trajectory(
            checker=checker, trajectory=candidate.trajectory
        ).collision_free:
            return candidate
    return TimeSegments(path, **scales)


def TimeWithKto(
    path: np.ndarray,
    *,
    velocity_scale: float = 1.0,
    acceleration_scale: float = 1.0,
    num_control_points: int = 12,
    waypoint_tolerance: float = 0.05,
) -> TimedTrajectory:
    """Drake's KinematicTrajectoryOptimization, seeded with ``path`` (not checked).

    Minimises duration and path length under joint position, velocity and
    acceleration bounds, rest to rest, passing within ``waypoint_tolerance`` (rad, per
    joint) of each interior waypoint. It knows nothing of obstacles (collision
    constraints make it fail on blocked queries, DESIGN §7), so its result must pass
    a certified collision check before use; it starts from the collision-free path.

    Raises:
        RuntimeError: the optimiser failed.
    """
    path = np.asarray(path, dtype=float)
    seed = TimeSegments(
        path, velocity_scale=velocity_scale, acceleration_scale=acceleration_scale
    )
    trajopt = KinematicTrajectoryOptimization(
        7, num_control_points, spline_order=4, duration=seed.duration
    )
    # Initial guess: the segment path sampled at the B-spline's Greville abscissae.
    basis = trajopt.basis()
    knots = np.asarray(basis.knots())
    greville = [
        knots[i + 1 : i + basis.order()].mean() for i in range(num_control_points)
    ]
    chord = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s_way = np.concatenate([[0.0], np.cumsum(chord)]) / chord.sum()
    control = [
        np.array([np.interp(g, s_way, path[:, j]) for j in range(7)])[:, None]
        for g in greville
    ]
    trajopt.SetInitialGuess(BsplineTrajectory(basis, control))
    v = velocity_scale * V_MAX
    a = acceleration_scale * A_MAX
    trajopt.AddPositionBounds(Q_LOWER, Q_UPPER)
    trajopt.AddVelocityBounds(-v, v)
    trajopt.AddAccelerationBounds(-a, a)
    trajopt.AddDurationConstraint(1e-2, 10 * seed.duration + 1.0)
    trajopt.AddPathPositionConstraint(path[0], path[0], 0.0)
    trajopt.AddPathPositionConstraint(path[-1], path[-1], 1.0)
    # Stay near the checked path: through a box around each interior waypoint (at
    # its arc-length fraction), so corners are rounded, not cut into obstacles.
    for k in range(1, len(path) - 1):
        trajopt.AddPathPositionConstraint(
            path[k] - waypoint_tolerance, path[k] + waypoint_tolerance, s_way[k]
        )
    trajopt.AddPathVelocityConstraint(np.zeros(7), np.zeros(7), 0.0)
    trajopt.AddPathVelocityConstraint(np.zeros(7), np.zeros(7), 1.0)
    trajopt.AddDurationCost(1.0)
    trajopt.AddPathLengthCost(1.0)
    result = Solve(trajopt.prog())
    if not result.is_success():
        raise RuntimeError(
            f"KinematicTrajectoryOptimization failed: {result.get_solution_result()}"
        )
    return TimedTrajectory(
        trajectory=trajopt.ReconstructTrajectory(result), method="kto"
    )
