"""The reaching planner: checks, RRT-Connect, shortcutting and timing for one query.

``plan(checker=, q_start=, q_goal=, config=, rng=)`` validates the query (each kind of
bad query has its own failure reason), tries the straight edge, runs RRT-Connect,
shortcuts the path and times it with Toppra. ``MakePandaCollisionChecker`` builds the
checker of a scene; build it once per scene and plan many queries on it.
"""

from __future__ import annotations

import dataclasses as dc
import time

import numpy as np
from pydrake.trajectories import Trajectory

from w2s_drake.planning.collision_checker import (
    HandAttachment,
    MakePlanningDiagram,
    PandaCollisionChecker,
)
from w2s_drake.planning.hand_retreat import hand_retreat
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.planning.rrt_connect import rrt_connect
from w2s_drake.planning.shortcutting import (
    greedy_shortcut,
    path_length,
    random_shortcut,
)
from w2s_drake.planning.time_parameterisation import TimePath
from w2s_drake.scenes.spec import SceneSpec

# Why a query failed; "" on success.
FAILURE_REASONS = (
    "start_out_of_limits",
    "goal_out_of_limits",
    "invalid_start",  # the start is in collision (clearance included)
    "invalid_goal",  # the goal is in collision
    "timeout",  # no path within PlannerConfig.time_limit (wall clock)
    "planning_failed",  # no path within PlannerConfig.max_iterations
)


class MalformedQueryError(ValueError):
    """A configuration is not 7 finite numbers."""


@dc.dataclass
class PlanResult:
    """The outcome of one planning query."""

    success: bool
    # One of FAILURE_REASONS, or "" on success.
    failure_reason: str
    # A one-line explanation (e.g. which bodies collide at an invalid start).
    message: str
    # Wall-clock time of checks, search and shortcutting, s (timing excluded).
    planning_time: float
    # The part of planning_time spent before shortcutting (checks and search), s.
    search_time: float = 0.0
    # Wall-clock time of the time parameterisation (and smoothing), s.
    timing_time: float = 0.0
    # Waypoints start..goal (K, 7) rad after shortcutting; None on failure.
    path: np.ndarray | None = None
    # The path before shortcutting (K0, 7).
    raw_path: np.ndarray | None = None
    # Joint-space length of ``path``, rad.
    path_length: float = 0.0
    # Collision checks: configurations Drake evaluated (edge interiors included),
    # and the queries that asked for them (configurations, edges).
    collision_checks: int = 0
    config_checks: int = 0
    edge_checks: int = 0
    iterations: int = 0
    # The timed trajectory q(t) (7 rows), when requested and planning succeeded.
    trajectory: Trajectory | None = None
    # "segments", "spline" or "kto" ("" when not timed).
    timing_method: str = ""

    @property
    def duration(self) -> float:
        """The trajectory's duration, s (0 when not timed)."""
        if self.trajectory is None:
            return 0.0
        return self.trajectory.end_time() - self.trajectory.start_time()

    def to_json(self) -> dict:
        """A JSON-ready summary (paths as lists of lists)."""
        return {
            "success": self.success,
            "failure_reason": self.failure_reason,
            "message": self.message,
            "planning_time_s": self.planning_time,
            "search_time_s": self.search_time,
            "timing_time_s": self.timing_time,
            "path_length_rad": self.path_length,
            "collision_checks": self.collision_checks,
            "config_checks": self.config_checks,
            "edge_checks": self.edge_checks,
            "iterations": self.iterations,
            "num_waypoints": 0 if self.path is None else len(self.path),
            "path": None if self.path is None else self.path.tolist(),
            "duration_s": self.duration,
            "timing_method": self.timing_method,
        }


def MakePandaCollisionChecker(
    *,
    scene: SceneSpec | None,
    config: PlannerConfig,
    attached: HandAttachment | None = None,
) -> PandaCollisionChecker:
    """The collision checker of the Panda in ``scene`` (None: the robot alone).

    ``attached``: an object of the scene the closed hand carries (a place
    episode's held object): welded to the TCP at its grasp, it is checked against
    the scene and the arm as robot geometry, and the fingers are held at its width.
    """
    diagram, panda = MakePlanningDiagram(scene=scene, attached=attached)
    if attached is None:
        return PandaCollisionChecker(diagram=diagram, panda=panda, config=config)
    return PandaCollisionChecker(
        diagram=diagram,
        panda=panda,
        config=dc.replace(config, finger_width=attached.width),
        attached=attached.name,
    )


def as_configuration(q, name: str = "q") -> np.ndarray:
    """Converts q to a (7,) float array.

    Raises:
        MalformedQueryError: not 7 numbers, or a NaN / infinite entry.
    """
    try:
        q = np.asarray(q, dtype=float)
    except (TypeError, ValueError) as e:
        raise MalformedQueryError(f"{name}: not a vector of numbers ({e})") from None
    if q.shape != (7,):
        raise MalformedQueryError(
            f"{name}: need 7 joint angles (rad), got shape {q.shape}"
        )
    if not np.all(np.isfinite(q)):
        raise MalformedQueryError(f"{name}: has non-finite entries {q.tolist()}")
    return q


def plan(
    *,
    checker: PandaCollisionChecker,
    q_start,
    q_goal,
    config: PlannerConfig,
    rng: np.random.Generator,
    timed: bool = True,
) -> PlanResult:
    """Plans a collision-free joint path from q_start to q_goal.

    Args:
        checker: The scene's checker (its clearance applies).
        q_start, q_goal: 7 arm joint angles each, rad.
        config: Search, shortcut and timing settings. ``config.time_limit`` (wall
            clock) bounds checks, search and shortcutting; ``config.max_iterations``
            bounds RRT-Connect. With ``time_limit=math.inf`` only the iterations do,
            and the result does not depend on the machine's speed or load.
        rng: The only randomness; the same seed gives the same path (exactly so
            with ``time_limit=math.inf``; under a wall-clock limit as long as it is
            not reached).
        timed: Also time the path with Toppra (``PlanResult.trajectory``).

    Raises:
        MalformedQueryError: q_start or q_goal is not 7 finite numbers.
    """
    q_start = as_configuration(q_start, "start")
    q_goal = as_configuration(q_goal, "goal")
    t_begin = time.perf_counter()
    deadline = t_begin + config.time_limit  # math.inf: never passed.
    checker.reset_counters()

    def failure(reason: str, message: str, iterations: int = 0) -> PlanResult:
        return PlanResult(
            success=False,
            failure_reason=reason,
            message=message,
            planning_time=time.perf_counter() - t_begin,
            search_time=time.perf_counter() - t_begin,
            collision_checks=checker.configurations_checked,
            config_checks=checker.config_checks,
            edge_checks=checker.edge_checks,
            iterations=iterations,
        )

    # 1. Joint limits, then collisions (one batched check of both ends).
    for name, q in (("start", q_start), ("goal", q_goal)):
        if not checker.in_limits(q):
            bad = np.flatnonzero((q < checker.q_lower) | (q > checker.q_upper))
            joints = ", ".join(
                f"joint{i + 1}={q[i]:.4f} not in [{checker.q_lower[i]:.4f}, "
                f"{checker.q_upper[i]:.4f}]"
                for i in bad
            )
            return failure(f"{name}_out_of_limits", f"{name} out of limits: {joints}")
    free = checker.check_configs(np.stack([q_start, q_goal]))
    for name, q, ok in (("start", q_start, free[0]), ("goal", q_goal, free[1])):
        if not ok:
            # Real signed distances (negative: penetration), closest first.
            pairs = checker.colliding_pairs(q)
            what = ", ".join(f"{a}-{b} {d * 1000:.1f} mm" for a, b, d in pairs[:3])
            more = f" and {len(pairs) - 3} more" if len(pairs) > 3 else ""
            limits = f"clearance {checker.config.clearance * 1000:g} mm" + (
                f", self {checker.config.self_clearance * 1000:g} mm"
                if checker.config.self_clearance > 0
                else ""
            )
            return failure(
                f"invalid_{name}",
                f"{name} closer than its clearance ({limits}): {what}{more}",
            )
    # 2. The straight edge first: it is free in open scenes.
    if checker.check_edge(q_start, q_goal):
        raw, iterations = np.stack([q_start, q_goal]), 0
    else:
        # 3. Seed the trees with the hands' retreats out of narrow spaces
        # (hand_retreat.py): the goal's first, which often sees the start already;
        # then RRT-Connect.
        raw = None
        chains = [q_start[None], q_goal[None]]
        if config.retreat_distance > 0:
            chains[1] = hand_retreat(
                checker,
                q_goal,
                distance=config.retreat_distance,
                keep_clear=config.retreat_keep_clear,
                slide=config.retreat_slide,
            )
            if len(chains[1]) > 1 and checker.check_edge(q_start, chains[1][-1]):
                raw, iterations = np.concatenate([q_start[None], chains[1][::-1]]), 0
            else:
                chains[0] = hand_retreat(
                    checker,
                    q_start,
                    distance=config.retreat_distance,
                    keep_clear=config.retreat_keep_clear,
                    slide=config.retreat_slide,
                )
        if raw is None:
            search = rrt_connect(
                checker=checker,
                q_start=q_start,
                q_goal=q_goal,
                rng=rng,
                max_step=config.max_step,
                goal_bias=config.goal_bias,
                max_iterations=config.max_iterations,
                deadline=deadline,
                start_chain=chains[0],
                goal_chain=chains[1],
            )
            if search.path is None:
                if search.status == "timeout":
                    return failure(
                        "timeout",
                        f"no path within {config.time_limit} s "
                        f"({search.iterations} iterations, {search.nodes} nodes)",
                        search.iterations,
                    )
                return failure(
                    "planning_failed",
                    f"no path within {config.max_iterations} iterations "
                    f"({search.nodes} nodes)",
                    search.iterations,
                )
            raw, iterations = search.path, search.iterations
    search_time = time.perf_counter() - t_begin
    # 4. Shortcutting (bounded by the same deadline).
    path = greedy_shortcut(raw, checker, ends_blocked=len(raw) > 2, deadline=deadline)
    cut = random_shortcut(
        path,
        checker,
        iterations=config.shortcut_iterations,
        rng=rng,
        deadline=deadline,
    )
    if len(cut) != len(path) or not np.array_equal(cut, path):
        path = greedy_shortcut(cut, checker, deadline=deadline)
    planning_time = time.perf_counter() - t_begin
    result = PlanResult(
        success=True,
        failure_reason="",
        message=f"{len(path)} waypoints",
        planning_time=planning_time,
        search_time=search_time,
        path=path,
        raw_path=raw,
        path_length=path_length(path),
        collision_checks=checker.configurations_checked,
        config_checks=checker.config_checks,
        edge_checks=checker.edge_checks,
        iterations=iterations,
    )
    # 5. Toppra timing (optionally smoothed, accepted only when certified).
    if timed:
        t_timing = time.perf_counter()
        timed_trajectory = TimePath(
            path,
            checker=checker,
            smoothing=config.smoothing,
            velocity_scale=config.velocity_scale,
            acceleration_scale=config.acceleration_scale,
        )
        result.trajectory = timed_trajectory.trajectory
        result.timing_method = timed_trajectory.method
        result.timing_time = time.perf_counter() - t_timing
    return result
