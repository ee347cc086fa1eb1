"""PlannerConfig: every setting of the reaching planner, as one typed dataclass."""

# No ``from __future__ import annotations``: Drake's YAML reader needs real types.
import dataclasses as dc
import math

from w2s_drake.robot.panda import FINGER_MAX

SMOOTHING = ("none", "spline", "kto")


@dc.dataclass
class PlannerConfig:
    """Settings of the collision checker, RRT-Connect, shortcutting and timing.

    Round-trips through YAML (``yaml_dump_typed`` / ``yaml_load_typed``).
    """

    # Clearance margin: robot-environment pairs closer than this count as colliding, m.
    clearance: float = 0.01
    # Clearance between robot links (self collision), m.
    self_clearance: float = 0.0
    # The screen's margin delta, m: Drake's boolean check with every padding raised
    # by delta proves a configuration delta clear, so edges are sampled 2 delta of
    # robot-point travel apart and need exact distances only where they come
    # closer than delta (collision_checker.py, edge_certificate.py).
    screen_margin: float = 0.01
    # How far exact margins are measured, m (>= screen_margin): straight edges are
    # sampled 2 x this of robot-point travel apart on Drake's signed distances and
    # halved where the margins are smaller.
    margin_horizon: float = 0.05
    # Finger opening during the motion (the two fingers together), m.
    finger_width: float = 2 * FINGER_MAX
    # Wall-clock budget for one query (checks, search and shortcutting), s.
    # math.inf (YAML ``.inf``): no clock at all, max_iterations alone bounds the
    # search, so a seeded query gives the same path, iterations and checks on any
    # machine at any load (the budget the tests use; a wall-clock limit fails
    # queries when the machine is busy and cuts shortcutting at a load-dependent
    # point).
    time_limit: float = 1.0
    # Cap on RRT-Connect iterations: the clock-independent budget, in force
    # whatever time_limit is. Everything else a query does is bounded by its own
    # counts (the retreat by retreat_distance, shortcutting by the path's
    # waypoints and shortcut_iterations).
    max_iterations: int = 20_000
    # Longest joint-space step one RRT extension takes, rad (Euclidean in 7-d).
    max_step: float = 1.0
    # Probability of extending towards the other tree's root instead of a sample.
    goal_bias: float = 0.1
    # Before RRT-Connect, seed each tree with the hand backing out along its own
    # axis by up to this far, m (hand_retreat.py; 0 turns it off).
    retreat_distance: float = 0.35
    # Along the retreat, robot pairs whose margin is below this also ask to rise to
    # it (Drake's distance Jacobians in the least-squares step), so the hand
    # slides off a side wall it would graze instead of stopping, m (0: off). Off by
    # default: at 0.02 it gave the same chains on the quick hard set's deep-shelf
    # and under-table goals and the same solved queries (docs/planning.md).
    retreat_keep_clear: float = 0.0
    # The retreat slides along the walls it passes: each step's direction the
    # nearest to the leg's that opens or keeps the near pairs' margins
    # (passage_retreat.py; retreat_keep_clear then unused). On: it gets the hand
    # out of every quick deep shelf (docs/planning.md).
    retreat_slide: bool = True
    # Random corner cuts after the greedy pass (0 turns the random pass off).
    shortcut_iterations: int = 0
    # "none": straight segments with a stop at each waypoint; "spline": a cubic
    # through the waypoints, kept only if certified (motion_check.py); "kto": Drake's
    # KinematicTrajectoryOptimization seeded with the path, same acceptance test.
    smoothing: str = "spline"
    # Fractions of the Panda's velocity / acceleration limits the timing may use.
    velocity_scale: float = 1.0
    acceleration_scale: float = 1.0
    # Threads for batched collision checks (1 = serial; the two-core machines
    # here are shared, see docs/planning.md for the measurement).
    num_threads: int = 1
    # Bound margins first from a sphere cover of the robot in numpy
    # (sphere_model.py), asking Drake only where the bound is below what a check
    # needs. Off by default: measured 1.4x less CPU on the hard set but 2.3x more
    # on a wall query and no gain on the env 1-6 set (docs/planning.md).
    sphere_bound: bool = False
    # Bound each straight edge's robot-point travel from its two ends' link
    # geometry (local_reach.py) rather than from the stretched-out arm alone.
    local_reach: bool = True

    def __post_init__(self):
        positive = {
            "max_step": self.max_step,
            "screen_margin": self.screen_margin,
            "velocity_scale": self.velocity_scale,
            "acceleration_scale": self.acceleration_scale,
        }
        for name, value in positive.items():
            if not (
                isinstance(value, (int, float)) and math.isfinite(value) and value > 0
            ):
                raise ValueError(
                    f"PlannerConfig.{name}: must be positive, got {value!r}"
                )
        # math.inf is allowed here: no wall clock (see the field).
        if not (isinstance(self.time_limit, (int, float)) and self.time_limit > 0):
            raise ValueError(
                "PlannerConfig.time_limit: must be positive (math.inf: no wall "
                f"clock), got {self.time_limit!r}"
            )
        for name in (
            "clearance",
            "self_clearance",
            "retreat_distance",
            "retreat_keep_clear",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"PlannerConfig.{name}: must be >= 0, got {value!r}")
        if not self.margin_horizon >= self.screen_margin:
            raise ValueError(
                "PlannerConfig.margin_horizon: must be >= screen_margin = "
                f"{self.screen_margin!r}, got {self.margin_horizon!r}"
            )
        if not 0 <= self.finger_width <= 2 * FINGER_MAX:
            raise ValueError(
                f"PlannerConfig.finger_width: must be in [0, {2 * FINGER_MAX}] m, "
                f"got {self.finger_width!r}"
            )
        if not 0 <= self.goal_bias < 1:
            raise ValueError(
                f"PlannerConfig.goal_bias: must be in [0, 1), got {self.goal_bias!r}"
            )
        if self.max_iterations < 1:
            raise ValueError(
                "PlannerConfig.max_iterations: must be >= 1, "
                f"got {self.max_iterations!r}"
            )
        if self.shortcut_iterations < 0:
            raise ValueError(
                "PlannerConfig.shortcut_iterations: must be >= 0, "
                f"got {self.shortcut_iterations!r}"
            )
        if self.smoothing not in SMOOTHING:
            raise ValueError(
                f"PlannerConfig.smoothing: {self.smoothing!r} is not one of {SMOOTHING}"
            )
        if self.velocity_scale > 1 or self.acceleration_scale > 1:
            raise ValueError(
                "PlannerConfig.velocity_scale / acceleration_scale: at most 1, got "
                f"{self.velocity_scale!r} / {self.acceleration_scale!r}"
            )
        if self.num_threads < 1:
            raise ValueError(
                f"PlannerConfig.num_threads: must be >= 1, got {self.num_threads!r}"
            )
