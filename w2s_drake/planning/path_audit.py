"""An independent dense audit of returned motions, for the benchmark.

The planner's own certificate (edge_certificate.py) is a proof; this is the
empirical check that the benchmark reports beside it, sharing none of its code: a
separate Drake SceneGraphCollisionChecker padded by exactly the clearance, asked at
configurations no more than ``spacing`` (2 mm) of robot-point travel apart along each
path or trajectory, and Drake's signed distances wherever that fails (how deep into
the clearance, and whether into contact).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.planning import SceneGraphCollisionChecker
from pydrake.trajectories import Trajectory

from w2s_drake.planning.collision_checker import (
    MakePlanningDiagram,
    PandaCollisionChecker,
)
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.scenes.spec import SceneSpec


@dc.dataclass
class Audit:
    """What a dense audit of one motion found."""

    # Configurations asked.
    samples: int
    # Some sample is closer than the clearance (robot-environment or self).
    inside_clearance: bool = False
    # Some sample is in contact (a signed distance below zero).
    in_contact: bool = False
    # The deepest intrusion into the clearance found, m (0 when none).
    depth: float = 0.0


class PathAudit:
    """Dense checks of motions in one scene at the planner's clearance.

    Args:
        scene: The scene (objects welded where they stand, as for planning).
        config: The planner's settings (clearance, self clearance, finger width).
        planning_checker: The planner's checker of the same scene, for its
            configuration template (the fingers' opening) and its reach bound R.
        spacing: Largest robot-point travel between audited samples, m.
    """

    def __init__(
        self,
        *,
        scene: SceneSpec,
        config: PlannerConfig,
        planning_checker: PandaCollisionChecker,
        spacing: float = 0.002,
    ):
        diagram, panda = MakePlanningDiagram(scene=scene)
        self._checker = SceneGraphCollisionChecker(
            model=diagram,
            robot_model_instances=[panda.instance],
            edge_step_size=0.01,
            env_collision_padding=config.clearance,
            self_collision_padding=config.self_clearance,
        )
        self._clearance = config.clearance
        self._full_q = planning_checker.full_q
        self._reach = planning_checker.bounds.joint_reach
        self.spacing = spacing

    def audit_path(self, path: np.ndarray) -> Audit:
        """Audits the straight segments through the waypoints path (K, 7)."""
        path = np.atleast_2d(np.asarray(path, dtype=float))
        pieces = [path[:1]]
        for a, b in zip(path[:-1], path[1:], strict=True):
            n = max(1, int(np.ceil(np.abs(b - a) @ self._reach / self.spacing)))
            s = np.arange(1, n + 1) / n
            pieces.append(a + s[:, None] * (b - a))
        return self._audit(np.concatenate(pieces))

    def audit_trajectory(self, trajectory: Trajectory) -> Audit:
        """Audits a 7-row joint trajectory, sampled in time at ``spacing``.

        A fine grid first measures the travel; the samples then follow it so that
        the travel between consecutive ones is at most ``spacing`` (on the grid).
        """
        t0, t1 = trajectory.start_time(), trajectory.end_time()
        fine = np.linspace(t0, t1, 4001)
        Q = trajectory.vector_values(fine).T
        travel = np.concatenate(
            [[0.0], np.cumsum(np.abs(np.diff(Q, axis=0)) @ self._reach)]
        )
        n = max(1, int(np.ceil(travel[-1] / self.spacing)))
        t = np.interp(np.linspace(0.0, travel[-1], n + 1), travel, fine)
        return self._audit(trajectory.vector_values(t).T)

    def _audit(self, Q: np.ndarray) -> Audit:
        full = list(self._full_q(Q))
        free = np.asarray(self._checker.CheckConfigsCollisionFree(full), dtype=bool)
        audit = Audit(samples=len(Q))
        if free.all():
            return audit
        audit.inside_clearance = True
        for k in np.flatnonzero(~free):
            # Distances come padded by the clearance (robot-environment pairs).
            clearance = self._checker.CalcRobotClearance(full[k], 0.0)
            padded = np.asarray(clearance.distances())
            if len(padded):
                audit.depth = max(audit.depth, float(-padded.min()))
                pads = np.array(
                    [
                        self._checker.GetPaddingBetween(a, b)
                        for a, b in zip(
                            clearance.robot_indices(),
                            clearance.other_indices(),
                            strict=True,
                        )
                    ]
                )
                audit.in_contact |= bool(((padded + pads) < 0).any())
        return audit
