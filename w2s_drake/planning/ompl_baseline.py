"""OMPL's RRT-Connect on the same Drake collision checker: the benchmark's baseline.

Uses the pip ``ompl`` 2.x bindings (optional dependency ``planning-baselines``). The
state validity checker and the motion validator call the very PandaCollisionChecker
our planner uses (same clearance, same edge resolution), and RRT-Connect's range is
our ``PlannerConfig.max_step``, so the two planners differ only in the search.
"""

from __future__ import annotations

import dataclasses as dc
import math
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
    # RRT-Connect iterations run, where plan() had a max_iterations (else 0).
    iterations: int = 0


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
        self,
        q_start: np.ndarray,
        q_goal: np.ndarray,
        time_limit: float = math.inf,
        *,
        max_iterations: int | None = None,
    ) -> OmplResult:
        """Plans one query within a wall-clock limit, an iteration cap or both.

        Args:
            q_start, q_goal: (7,) rad.
            time_limit: Wall-clock seconds for the search (math.inf: no clock).
            max_iterations: Cap on RRT-Connect's iterations (None: no cap). A
                budget that does not depend on the machine's load (as
                PlannerConfig(time_limit=math.inf, max_iterations=N) for ours):
                OMPL's IterationTerminationCondition, which the Python bindings
                lack, so counted here: RRT-Connect asks its termination condition
                once per iteration (and once more only where the goal state is
                invalid). A query stopped by it reports OMPL's "Timeout" status.

        Raises:
            ValueError: neither bounds the search, or a non-positive bound.
        """
        if not time_limit > 0:
            raise ValueError(f"time_limit: must be positive, got {time_limit!r}")
        if max_iterations is None and math.isinf(time_limit):
            raise ValueError("plan: give a finite time_limit or a max_iterations")
        if max_iterations is not None and not (
            isinstance(max_iterations, (int, np.integer)) and max_iterations >= 1
        ):
            raise ValueError(
                f"max_iterations: must be an integer >= 1, got {max_iterations!r}"
            )
        self._setup.clear()
        start, goal = self._space.allocState(), self._space.allocState()
        for i in range(7):
            start[i], goal[i] = float(q_start[i]), float(q_goal[i])
        self._setup.setStartAndGoalStates(start, goal)
        t0 = time.perf_counter()
        counter = None
        if max_iterations is None:
            status = self._setup.solve(time_limit)
        else:
            ob = self._ob
            counter = _IterationCount(max_iterations)
            condition = ob.PlannerTerminationCondition(counter)
            if math.isfinite(time_limit):
                condition = ob.plannerOrTerminationCondition(
                    condition, ob.timedPlannerTerminationCondition(time_limit)
                )
            status = self._setup.solve(condition)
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
            success=exact,
            status=str(status),
            planning_time=elapsed,
            path=path,
            iterations=counter.calls if counter is not None else 0,
        )


class _IterationCount:
    """A termination condition's function: False (go on) ``limit`` times, then
    True, as OMPL's C++ IterationTerminationCondition; ``calls`` counts the Falses.
    """

    def __init__(self, limit: int):
        self.limit, self.calls = limit, 0

    def __call__(self) -> bool:
        if self.calls < self.limit:
            self.calls += 1
            return False
        return True


_SEEDED = []


def _seed_once(ou, seed: int) -> None:
    # OMPL's seed applies to RNGs created afterwards and may be set once per process.
    if not _SEEDED:
        ou.RNG.setSeed(int(seed))
        _SEEDED.append(seed)
