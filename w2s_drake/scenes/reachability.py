"""Is a scene usable by the Panda? Robot clearance at home, and reachable targets.

``RobotScene`` builds the Panda (welded at the world origin) together with a scene.
``robot_interpenetrations`` lists scene objects that overlap the robot at its home
configuration (the station's start). ``reach`` solves an inverse-kinematics problem:
the TCP (``panda_tcp``) at a point, the gripper's approach axis (the hand's +z) within a
cone, joint limits, and, optionally, every robot body clear of the environment by
``margin`` (only the target itself may touch the hand and fingers).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet
from pydrake.multibody.inverse_kinematics import (
    InverseKinematics,
    MinimumDistanceLowerBoundConstraint,
)
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.solvers import SnoptSolver, Solve, SolverOptions
from pydrake.systems.framework import DiagramBuilder

from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.scenes.scene_models import (
    AddScene,
    Interpenetration,
    find_interpenetrations,
)


@dc.dataclass(frozen=True)
class ReachResult:
    """The outcome of a reachability query."""

    reachable: bool
    # The arm configuration found (7 joints), or None.
    q: np.ndarray | None
    # Position error of the TCP at q, m (inf when unreachable).
    error: float


class RobotScene:
    """The Panda and a scene in one plant, for clearance and reachability queries.

    Args:
        scene: The scene.
        decomposition: coacd parameters and cache for Mesh shapes.
    """

    def __init__(
        self, scene: sp.SceneSpec, *, decomposition: DecompositionConfig | None = None
    ):
        builder = DiagramBuilder()
        # SAP so the fingers' coupler (mimic) constraint is parsed.
        config = MultibodyPlantConfig(
            time_step=1e-3, discrete_contact_approximation="sap"
        )
        self.plant, self.scene_graph = AddMultibodyPlant(config, builder)
        self.model = panda.AddPanda(plant=self.plant)
        self.bodies = AddScene(
            scene=scene, plant=self.plant, decomposition=decomposition
        )
        self.plant.Finalize()
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = self.plant.GetMyContextFromRoot(self.context)
        self._arm = panda.arm_joint_indices(self.plant, self.model.instance)
        self.set_arm(panda.Q_HOME)

    def set_arm(self, q: np.ndarray) -> None:
        """Sets the arm joints (fingers stay at their defaults)."""
        positions = self.plant.GetPositions(self.plant_context).copy()
        positions[self._arm] = q
        self.plant.SetPositions(self.plant_context, positions)

    def robot_interpenetrations(
        self, tolerance: float = 1e-3
    ) -> list[Interpenetration]:
        """Pairs of (robot body, scene object) that overlap at the current arm pose."""
        found = find_interpenetrations(
            self.plant, self.plant_context, tolerance=tolerance
        )
        prefix = self.plant.GetModelInstanceName(self.model.instance) + "/"
        return [
            p
            for p in found
            if p.name_a.startswith(prefix) != p.name_b.startswith(prefix)
        ]

    def reach(
        self,
        p_WT: np.ndarray,
        *,
        approach_W: np.ndarray,
        cone: float,
        rng: np.random.Generator,
        margin: float | None = 0.005,
        position_tolerance: float = 0.01,
        starts: int = 3,
        allow_touching: str | None = None,
    ) -> ReachResult:
        """Solves for q with the TCP at p_WT approaching within ``cone`` of approach_W.

        Args:
            p_WT: The point the TCP must reach, world, m.
            approach_W: Axis of the cone for the hand's +z axis (unit, world).
            cone: Half-angle of the cone, rad.
            rng: The random source of the initial guesses (after Q_HOME).
            margin: Least distance from the robot to the environment, m; None skips
                collision avoidance (kinematic reachability only).
            position_tolerance: Half-width of the box the TCP must lie in, m.
            starts: How many initial guesses to try.
            allow_touching: An object the hand and fingers may touch (the target).
        """
        # IK works on the diagram's own plant context, so that collision queries see the
        # SceneGraph (and its transient filters); the start positions are restored.
        plant, ik_context = self.plant, self.plant_context
        q0 = plant.GetPositions(ik_context).copy()
        tcp = plant.GetFrameByName(self.model.tcp_frame, self.model.instance)
        filters = self._apply_filters(allow_touching) if margin is not None else []
        # Two programs: the kinematic one finds a start for the one with collisions.
        kinematic = self._ik(p_WT, approach_W, cone, position_tolerance, None, q0)
        full = self._ik(p_WT, approach_W, cone, position_tolerance, margin, q0)
        guesses = [panda.Q_HOME] + [
            rng.uniform(panda.Q_LOWER, panda.Q_UPPER) for _ in range(starts - 1)
        ]
        options = SolverOptions()
        options.SetOption(SnoptSolver.id(), "Major iterations limit", 150)
        try:
            for guess in guesses:
                q_init = q0.copy()
                q_init[self._arm] = guess
                result = Solve(kinematic.prog(), q_init, options)
                if not result.is_success():
                    continue
                if margin is not None:
                    q_init = result.GetSolution(kinematic.q())
                    result = Solve(full.prog(), q_init, options)
                    if not result.is_success():
                        continue
                q = result.GetSolution((full if margin is not None else kinematic).q())
                plant.SetPositions(ik_context, q)
                X_WT = plant.CalcRelativeTransform(ik_context, plant.world_frame(), tcp)
                error = np.linalg.norm(X_WT.translation() - p_WT)
                return ReachResult(True, q[self._arm], float(error))
            return ReachResult(False, None, float("inf"))
        finally:
            plant.SetPositions(ik_context, q0)
            self._remove_filters(filters)

    def _ik(self, p_WT, approach_W, cone, tolerance, margin, q0) -> InverseKinematics:
        """The IK program: TCP position, approach cone, optional clearance."""
        plant, ik_context = self.plant, self.plant_context
        ik = InverseKinematics(plant, ik_context)
        tcp = plant.GetFrameByName(self.model.tcp_frame, self.model.instance)
        hand = plant.GetFrameByName(self.model.hand_frame, self.model.instance)
        tol = np.full(3, tolerance)
        world = plant.world_frame()
        ik.AddPositionConstraint(tcp, np.zeros(3), world, p_WT - tol, p_WT + tol)
        axis = np.asarray(approach_W, float)
        ik.AddAngleBetweenVectorsConstraint(world, axis, hand, [0, 0, 1], 0.0, cone)
        if margin is not None:
            ik.prog().AddConstraint(
                MinimumDistanceLowerBoundConstraint(
                    plant, margin, ik_context, None, 0.05
                ),
                ik.q(),
            )
        # Only the arm moves: pin the fingers.
        others = np.setdiff1d(np.arange(plant.num_positions()), self._arm)
        ik.prog().AddBoundingBoxConstraint(q0[others], q0[others], ik.q()[others])
        return ik

    def _apply_filters(self, allow_touching: str | None) -> list:
        """Transient filters: scene objects among themselves (they do not move), and the
        target against the hand and fingers; returns their ids."""
        sg_context = self.scene_graph.GetMyMutableContextFromRoot(self.context)
        manager = self.scene_graph.collision_filter_manager(sg_context)
        scene = GeometrySet(
            [g for b in self.bodies.bodies.values() for g in self._geometries(b)]
        )
        ids = [
            manager.ApplyTransient(CollisionFilterDeclaration().ExcludeWithin(scene))
        ]
        if allow_touching is not None:
            hand = GeometrySet(
                [
                    g
                    for n in ("panda_hand", "panda_leftfinger", "panda_rightfinger")
                    for g in self._geometries(
                        self.plant.GetBodyByName(n, self.model.instance).index()
                    )
                ]
            )
            target = GeometrySet(self._geometries(self.bodies.bodies[allow_touching]))
            declaration = CollisionFilterDeclaration().ExcludeBetween(target, hand)
            ids.append(manager.ApplyTransient(declaration))
        return ids

    def _geometries(self, body_index) -> list:
        body = self.plant.get_body(body_index)
        return list(self.plant.GetCollisionGeometriesForBody(body))

    def _remove_filters(self, ids: list) -> None:
        sg_context = self.scene_graph.GetMyMutableContextFromRoot(self.context)
        manager = self.scene_graph.collision_filter_manager(sg_context)
        for filter_id in ids:
            manager.RemoveDeclaration(filter_id)
