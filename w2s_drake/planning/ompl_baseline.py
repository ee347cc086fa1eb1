"""OMPL's RRT-Connect on the same Drake collision checker: the benchmark's baseline.

Uses the pip ``ompl`` 2.x bindings (optional dependency ``planning-baselines``). The
state validity checker and the motion validator call the very PandaCollisionChecker
our planner uses (same clearance, same edge resolution), and RRT-Connect's range is
our ``PlannerConfig.max_step``, so the two planners differ only in the search.
"""

from __future__ import annotations

import dataclasses as dc
import time

import numpy as np

from w2s_drake.planning.collision_checker import PandaCollisionChecker


@dc.dataclass
class OmplResult:
    """Outcome of one OMPL query."""

    success: bool
    # OMPL's planner status, e.g. "Exact solution", "Timeout".
    status: str
    # Wall-clock time of solve() (includes its start / goal validity checks), s.
    planning_time: float
    # Waypoints (K, 7) rad, or None.
    path: np.ndarray | None


class OmplRrtConnect:
    """An OMPL SimpleSetup with RRT-Connect over one scene's checker.

    Args:
        checker: The scene's PandaCollisionChecker.
        max_step: RRT-Connect range, rad.
        seed: Seeds OMPL's global RNG (takes effect once per process, OMPL's rule).
    """

    def __init__(self, *, checker: PandaCollisionChecker, max_step: float, seed: int):
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou

        ou.setLogLevel(ou.LOG_WARN)
        _seed_once(ou, seed)
        self._ob = ob
        space = ob.RealVectorStateSpace(7)
        bounds = ob.RealVectorBounds(7)
        for i in range(7):
            bounds.setLow(i, float(checker.q_lower[i]))
            bounds.setHigh(i, float(checker.q_upper[i]))
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)

        def _q(state) -> np.ndarray:
            return np.array([state[i] for i in range(7)])

        si.setStateValidityChecker(lambda state: checker.check_config(_q(state)))

        class _DrakeMotionValidator(ob.MotionValidator):
            """Checks a motion with the Drake checker's edge check."""

            def checkMotion(self, s1, s2) -> bool:  # noqa: N802 (OMPL's name)
                return checker.check_edge(_q(s1), _q(s2))

        # Keep references: OMPL holds them by pointer.
        self._validator = _DrakeMotionValidator(si)
        si.setMotionValidator(self._validator)
        si.setup()
        self._space, self._si = space, si
        self._setup = og.SimpleSetup(si)
        self._planner = og.RRTConnect(si)
        self._planner.setRange(max_step)
        self._setup.setPlanner(self._planner)

    def plan(
        self, q_start: np.ndarray, q_goal: np.ndarray, time_limit: float
    ) -> OmplResult:
        """Plans one query; the search runs for at most ``time_limit`` seconds."""
        self._setup.clear()
        start, goal = self._space.allocState(), self._space.allocState()
        for i in range(7):
            start[i], goal[i] = float(q_start[i]), float(q_goal[i])
        self._setup.setStartAndGoalStates(start, goal)
        t0 = time.perf_counter()
        status = self._setup.solve(time_limit)
        elapsed = time.perf_counter() - t0
        exact = bool(self._setup.haveExactSolutionPath())
        path = None
        if exact:
            solution = self._setup.getSolutionPath()
            path = np.array(
                [
                    [solution.getState(k)[i] for i in range(7)]
                    for k in range(solution.getStateCount())
                ]
            )
        return OmplResult(
            success=exact, status=str(status), planning_time=elapsed, path=path
        )


_SEEDED = []


def _seed_once(ou, seed: int) -> None:
    # OMPL's seed applies to RNGs created afterwards and may be set once per process.
    if not _SEEDED:
        ou.RNG.setSeed(int(seed))
        _SEEDED.append(seed)
