"""PandaCollisionChecker: Drake's SceneGraphCollisionChecker, in the 7 arm joints.

The checker's plant holds the Panda and the scene (MakePlanningDiagram: the objects
welded where they stand), so Drake's configurations are the plant's 9 positions (arm
and fingers). Planning happens in the 7 arm joints: this adapter writes them into a
template q whose fingers are held at a fixed opening. It also works on any diagram
with a Panda (free bodies then stay at their default poses).

Certified edges (edge_certificate.py). Every point of the robot moves at most
``D(dq) = sum_i R_i |dq_i|`` for a joint-space step dq, where R_i bounds the distance
of any robot collision geometry outboard of joint i from that joint's axis (computed
from the model below, valid in every configuration, by the triangle inequality along
the chain). A configuration's margin (its smallest signed distance minus the required
clearance) therefore changes by at most D between two configurations, and an edge is
accepted only when sampled so densely that every gap's travel is covered by the
margins at its two ends. Drake's checker here pads every pair by the clearance plus
``screen_margin`` (delta): a configuration that passes its boolean check has margin
>= delta, so an edge sampled at

    max_displacement = 2 delta   [m of robot-point travel]

is certified by boolean checks alone where it stays delta clear; samples that fail
the screen get their exact margin from Drake's signed distances
(CalcRobotClearance), and gaps the margins do not cover are halved. RRT moves walk
on this screen (measure_edge); whole straight edges (check_edge) are sampled on the
signed distances themselves, which measure margins up to ``margin_horizon``, so their
samples can be 2 x horizon apart where the edge stays that clear. ``edge_step =
max_displacement / |R|_2`` is the worst-case joint step. For the Panda model |R|_2 ~
2.1 m/rad, so the default delta = 1 cm gives max_displacement = 2 cm and edge_step
~0.0096 rad.

Straight edges (check_edge) bound their travel more tightly from their two ends'
link geometry (local_reach.py, ``local_reach``): the distance of the robot's
geometry from each arm axis there, and how fast it can change along the edge.

Before Drake, batches of 16 or more configurations get a lower bound of their margins
from a sphere cover of the robot in numpy (sphere_model.py, ``sphere_bound``): where
it proves what the check needs, Drake is not asked.
"""

from __future__ import annotations

import copy
import dataclasses as dc

import numpy as np
from pydrake.common import Parallelism
from pydrake.geometry import (
    CollisionFilterDeclaration,
    GeometrySet,
)
from pydrake.math import RigidTransform
from pydrake.multibody.tree import BodyIndex, JacobianWrtVariable
from pydrake.planning import (
    RobotDiagram,
    RobotDiagramBuilder,
    SceneGraphCollisionChecker,
)

from w2s_drake.planning.edge_certificate import (
    MIN_MARGIN,
    Motion,
    StraightMotion,
    advance,
    certify,
)
from w2s_drake.planning.local_reach import LocalReach
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.planning.reach_bounds import CalcRobotGeometryBounds
from w2s_drake.planning.sphere_model import SphereBound
from w2s_drake.robot.panda import (
    ARM_JOINTS,
    FINGER_JOINTS,
    Q_LOWER,
    Q_UPPER,
    AddPanda,
    PandaModel,
    arm_joint_indices,
)
from w2s_drake.scenes.scene_models import AddScene
from w2s_drake.scenes.spec import SceneSpec
from w2s_drake.station.station import MakeRobotDiagram

# Batches smaller than this skip the sphere cover (its numpy overhead, ~0.3-0.5 ms
# a call on the shared 2-core machine, exceeds a few Drake checks).
SPHERE_MIN_BATCH = 16


@dc.dataclass(frozen=True)
class HandAttachment:
    """An object of the scene that the closed hand carries (a place episode's held
    object): its name in the scene, its pose in the TCP frame E (the grasp), and the
    fingers' opening on it, m."""

    name: str
    X_EO: RigidTransform
    width: float


def MakePlanningDiagram(
    *, scene: SceneSpec | None, attached: HandAttachment | None = None
) -> tuple[RobotDiagram, PandaModel]:
    """A finalised RobotDiagram of the Panda and the scene, every object welded.

    The planner treats the scene as static, so free objects are welded to the world
    at their poses X_WO: configurations are then the Panda's 9 positions only, and
    Drake's checker never interpolates free-body quaternions (its construction-time
    self test of the interpolation compares them exactly and fails on some poses).
    With ``attached``, that object is welded to the TCP frame at X_EO instead, so it
    moves with the hand (PandaCollisionChecker then counts it as robot geometry).
    """
    if attached is None:
        return MakeRobotDiagram(scene=scene, time_step=0.0, static_objects=True)
    if scene is None or attached.name not in {o.name for o in scene.all_objects()}:
        raise ValueError(f"attached object {attached.name!r} is not in the scene")
    scene = copy.deepcopy(scene)
    for obj in scene.all_objects():
        obj.fixed = obj.name != attached.name
    builder = RobotDiagramBuilder(time_step=0.0)
    plant = builder.plant()
    model = AddPanda(plant=plant)
    bodies = AddScene(scene=scene, plant=plant)
    held = plant.get_body(bodies.bodies[attached.name])
    tcp = plant.GetFrameByName(model.tcp_frame, model.instance)
    plant.WeldFrames(tcp, held.body_frame(), attached.X_EO)
    plant.Finalize()
    # The hand and the fingers hold the object: those contacts are the grasp (for
    # every query on this diagram: the checker, MinimumDistance constraints).
    hand = [
        plant.GetBodyByName(name, model.instance)
        for name in ("panda_hand", "panda_leftfinger", "panda_rightfinger")
    ]
    builder.scene_graph().collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeBetween(
            GeometrySet(plant.GetCollisionGeometriesForBody(held)),
            GeometrySet(
                [g for b in hand for g in plant.GetCollisionGeometriesForBody(b)]
            ),
        )
    )
    return builder.Build(), model


class PandaCollisionChecker:
    """Collision queries on the 7 Panda arm joints, certified at the clearance.

    Wraps Drake's SceneGraphCollisionChecker (which it owns, with the diagram).
    Configurations are arrays of shape (7,) (one) or (N, 7) (a batch), radians. A
    configuration is free when its margin (module docstring) is positive; an edge
    or a motion is free when edge_certificate.certify proves it.
    """

    def __init__(
        self,
        *,
        diagram: RobotDiagram,
        panda: PandaModel,
        config: PlannerConfig,
        attached: str | None = None,
    ):
        """``attached``: the name of a body welded to the hand (MakePlanningDiagram's
        attached object): robot geometry here, its contact with the hand and the
        fingers that hold it filtered."""
        plant = diagram.plant()
        inspector = diagram.scene_graph().model_inspector()
        self.config = config
        robot_instances = [panda.instance]
        held = None
        if attached is not None:
            held = plant.GetBodyByName(attached)
            robot_instances.append(held.model_instance())
        self.bounds = CalcRobotGeometryBounds(
            plant=plant, inspector=inspector, panda=panda, extra=robot_instances[1:]
        )
        # The screen's margin delta, the largest robot-point travel between the
        # samples of an edge (m), and the worst-case joint step (rad).
        self.screen_margin = config.screen_margin
        self.margin_horizon = config.margin_horizon
        self.max_displacement = 2 * config.screen_margin
        # Sphere bounds at least this replace a distance query in check_edge, m.
        self.distance_accept = config.margin_horizon
        self.edge_step = self.max_displacement / self.bounds.reach_norm
        # The template q: fingers at finger_width, any free bodies at default poses.
        q = plant.GetPositions(plant.CreateDefaultContext())
        for name in FINGER_JOINTS:
            q[plant.GetJointByName(name, panda.instance).position_start()] = (
                config.finger_width / 2
            )
        self._q_template = q
        self._arm = arm_joint_indices(plant, panda.instance)
        self._body_names = {
            int(i): plant.get_body(BodyIndex(i)).name()
            for i in range(plant.num_bodies())
        }
        # Drake pads every pair by its clearance plus delta: its boolean check is
        # the screen (margin >= delta), its distances are reported padded.
        self.checker = SceneGraphCollisionChecker(
            model=diagram,
            robot_model_instances=robot_instances,
            edge_step_size=self.edge_step,
            env_collision_padding=config.clearance + config.screen_margin,
            self_collision_padding=config.self_clearance + config.screen_margin,
            implicit_context_parallelism=Parallelism(config.num_threads),
        )
        if held is not None:
            # The hand and its fingers hold the object: those contacts are the grasp.
            for name in ("panda_hand", "panda_leftfinger", "panda_rightfinger"):
                self.checker.SetCollisionFilteredBetween(
                    held, plant.GetBodyByName(name, panda.instance), True
                )
        self._parallelism = Parallelism(config.num_threads)
        self._plant = self.checker.plant()
        self._tcp = self._plant.GetFrameByName(panda.tcp_frame, panda.instance)
        self._arm_v = np.array(
            [
                self._plant.GetJointByName(n, panda.instance).velocity_start()
                for n in ARM_JOINTS
            ]
        )
        self.q_lower = Q_LOWER.copy()
        self.q_upper = Q_UPPER.copy()
        # Exact margins of recent configurations (path waypoints recur), by bytes.
        self._margin_cache: dict[bytes, float] = {}
        # The sphere cover's lower bounds (sphere_model.py), where it covers the
        # scene's shapes (else every margin comes from Drake).
        self.sphere_bound = None
        if config.sphere_bound:
            try:
                self.sphere_bound = SphereBound(
                    checker=self.checker,
                    instance=panda.instance,
                    q_template=self._q_template,
                    offset=config.screen_margin,
                )
            except ValueError:
                self.sphere_bound = None
        # Configuration-dependent reach bounds for straight edges (local_reach.py).
        self.local_reach = None
        if config.local_reach:
            try:
                self.local_reach = LocalReach(
                    checker=self.checker, instance=panda.instance, q_template=q
                )
            except ValueError:  # A robot shape the sphere cover cannot cover.
                self.local_reach = None
        self._reach_cache: dict[bytes, np.ndarray] = {}
        self.reset_counters()

    # --- adapter -----------------------------------------------------------------
    def full_q(self, q: np.ndarray) -> np.ndarray:
        """The plant's full q for arm joints q: (7,) -> (nq,), (N, 7) -> (N, nq)."""
        q = np.asarray(q, dtype=float)
        if q.ndim == 1:  # The common case, without broadcast_to's cost.
            out = self._q_template.copy()
            out[self._arm] = q
            return out
        out = np.broadcast_to(self._q_template, q.shape[:-1] + self._q_template.shape)
        out = out.copy()
        out[..., self._arm] = q
        return out

    def reset_counters(self) -> None:
        """Zeroes the counters.

        ``config_checks`` and ``edge_checks`` count queries (single or batched
        configurations, edges); ``configurations_checked`` counts the configurations
        Drake evaluated, edges' interiors included, and ``distance_queries`` those
        of them that also needed Drake's signed distances (the screen failed).
        """
        self.config_checks = 0
        self.edge_checks = 0
        self.configurations_checked = 0
        self.distance_queries = 0
        self.sphere_checks = 0

    # --- margins -----------------------------------------------------------------
    def _sphere_margins(self, Q: np.ndarray, need: float) -> np.ndarray:
        """Sphere-cover lower bounds of Q's margins where >= need, else -inf."""
        m = np.full(len(Q), -np.inf)
        # numpy's per-call cost (~20 array operations) pays only over a batch.
        if self.sphere_bound is not None and len(Q) >= SPHERE_MIN_BATCH:
            self.sphere_checks += len(Q)
            bound = self.sphere_bound.margins(Q, cap=need)
            ok = bound >= need
            m[ok] = np.minimum(bound[ok], self.margin_horizon)
        return m

    def margins(self, Q: np.ndarray) -> np.ndarray:
        """Lower bounds of the margins of Q (N, 7), m (module docstring).

        The sphere cover's bound first (where it proves at least delta); the
        screen's boolean check (one batched call) for the others: delta where it
        passes; Drake's signed distances for the rest (exact up to the horizon).
        """
        Q = np.atleast_2d(Q)
        m = self._sphere_margins(Q, self.screen_margin)
        todo = np.flatnonzero(m < self.screen_margin)
        if len(todo) == 0:
            return m
        self.configurations_checked += len(todo)
        screened = self.checker.CheckConfigsCollisionFree(
            list(self.full_q(Q[todo])), parallelize=self._parallelism
        )
        m[todo] = self.screen_margin
        for k in todo[np.logical_not(screened)]:
            m[k] = self.exact_margin(Q[k])
        return m

    def distance_margins(self, Q: np.ndarray) -> np.ndarray:
        """The margins of Q (N, 7) from Drake's signed distances, m.

        Where the sphere cover proves ``distance_accept`` (or more), its bound is
        used instead (a lower bound: the interval rule stays sound).
        """
        Q = np.atleast_2d(Q)
        m = self._sphere_margins(Q, self.distance_accept)
        todo = np.flatnonzero(m < self.distance_accept)
        self.configurations_checked += len(todo)
        for k in todo:
            m[k] = self.exact_margin(Q[k])
        return m

    def exact_margin(self, q: np.ndarray) -> float:
        """The margin of q from Drake's signed distances, m (at most the horizon)."""
        key = np.asarray(q, dtype=float).tobytes()
        cached = self._margin_cache.get(key)
        if cached is not None:
            return cached
        self.distance_queries += 1
        delta, horizon = self.screen_margin, self.margin_horizon
        clearance = self.checker.CalcRobotClearance(self.full_q(q), horizon - delta)
        # Distances come padded by (required clearance + delta).
        distances = np.asarray(clearance.distances())
        margin = float(distances.min()) + delta if len(distances) else horizon
        margin = min(margin, horizon)
        if len(self._margin_cache) > 4096:
            self._margin_cache.clear()
        self._margin_cache[key] = margin
        return margin

    # --- queries -----------------------------------------------------------------
    def check_config(self, q: np.ndarray) -> bool:
        """True iff q (7,) keeps the clearance (margin > 0)."""
        self.config_checks += 1
        return bool(self.margins(q)[0] > 0)

    def check_configs(self, Q: np.ndarray) -> np.ndarray:
        """Batched: a bool array (N,), True where Q[k] keeps the clearance."""
        Q = np.atleast_2d(Q)
        self.config_checks += len(Q)
        return self.margins(Q) > 0

    def displacement_bound(self, dq: np.ndarray) -> np.ndarray:
        """D(dq) = sum_i R_i |dq_i|: how far any robot point can move, m."""
        return np.abs(dq) @ self.bounds.joint_reach

    def certify(self, motion: Motion) -> bool:
        """True iff ``motion`` is proved to keep the clearance (edge_certificate)."""
        certified, _ = certify(motion, self.margins, gap=self.max_displacement)
        return certified

    def check_edge(self, q1: np.ndarray, q2: np.ndarray) -> bool:
        """True iff the straight joint-space edge q1 -> q2 is certified free.

        Sampled at max_displacement, coarse to fine in batches that double: a
        blocked edge is usually found in the first batches wherever along it the
        obstacle is (edge_certificate.certify).
        """
        self.edge_checks += 1
        q1, q2 = np.asarray(q1, dtype=float), np.asarray(q2, dtype=float)
        certified, _ = certify(
            StraightMotion(
                q1, q2, self.bounds.joint_reach, self.reach_at(np.stack([q1, q2]))
            ),
            self.distance_margins,
            gap=2 * self.margin_horizon,
        )
        return certified

    def reach_at(self, Q: np.ndarray) -> tuple[np.ndarray, ...] | None:
        """LocalReach of the rows of Q (one batch for the uncached), or None (off)."""
        if self.local_reach is None:
            return None
        keys = [q.tobytes() for q in Q]
        if len(self._reach_cache) > 4096:
            # Bounded memory: start afresh, before the look-ups (clearing after
            # them dropped a row found cached, a KeyError below).
            self._reach_cache.clear()
        todo = [k for k, key in enumerate(keys) if key not in self._reach_cache]
        if todo:
            for k, r in zip(todo, self.local_reach(Q[todo]), strict=True):
                self._reach_cache[keys[k]] = r
        return tuple(self._reach_cache[key] for key in keys)

    def check_edges(self, Q1: np.ndarray, Q2: np.ndarray) -> np.ndarray:
        """Edges Q1[k] -> Q2[k] (each as check_edge): a bool array (N,)."""
        Q1, Q2 = np.atleast_2d(Q1), np.atleast_2d(Q2)
        return np.array([self.check_edge(a, b) for a, b in zip(Q1, Q2, strict=True)])

    def measure_edge(self, q1: np.ndarray, q2: np.ndarray) -> float:
        """A certified free fraction alpha of q1 -> q2 (1: all; -1: q1 not free).

        The edge q1 -> q1 + alpha (q2 - q1) keeps the clearance (extend_edge).
        """
        return self.extend_edge(q1, q2)[0]

    def extend_edge(
        self, q1: np.ndarray, q2: np.ndarray, margin_1: float | None = None
    ) -> tuple[float, float]:
        """measure_edge's alpha, and a lower bound of the margin where it stops.

        From a q1 inside the screen's margin (a goal close to an object),
        conservative advancement (steps of its margin's worth of travel, bounded
        by q1's local reach where on: edge_certificate.advance) until a sample
        passes the screen; from there Drake's MeasureEdgeCollisionFree walks on at
        max_displacement, every sample it passes screened (margin >= delta).

        Args:
            margin_1: A known lower bound (> 0) of q1's margin (a tree node's),
                so that q1 is not checked again.
        Returns:
            (alpha, margin): the margin bound at q1 + alpha (q2 - q1), NaN where
            unknown (alpha 1 reached by advancement), m.
        """
        self.edge_checks += 1
        q1, q2 = np.asarray(q1, dtype=float), np.asarray(q2, dtype=float)
        m = float(self.margins(q1)[0]) if margin_1 is None else float(margin_1)
        if m <= MIN_MARGIN:
            return -1.0, m
        dq = q2 - q1
        if not dq.any():
            return 1.0, m
        s, reach_1 = 0.0, None
        if m < self.screen_margin and self.local_reach is not None:
            reach_1 = self.reach_at(q1[None])[0]
        for _ in range(32):
            if m >= self.screen_margin:
                break
            # Everything within travel m of q(s) keeps the clearance.
            s_next = s + advance(dq, self.bounds.joint_reach, reach_1, s, m)
            if s_next >= 1.0:
                return 1.0, np.nan
            m_next = float(self.margins(q1 + s_next * dq)[0])
            if m_next <= MIN_MARGIN:
                return s, m
            s, m = s_next, m_next
        else:
            return s, m
        q_s = q1 + s * dq
        delta = self.screen_margin
        steps = self.displacement_bound(q2 - q_s) / self.max_displacement
        if self.sphere_bound is not None and steps >= SPHERE_MIN_BATCH:
            alpha = self._walk(q_s, q2)
            return s + (1.0 - s) * alpha, (m if alpha == 0 else delta)
        self._set_edge_step(q2 - q_s)
        measure = self.checker.MeasureEdgeCollisionFree(
            self.full_q(q_s), self.full_q(q2)
        )
        alpha = float(measure.alpha_or(-1.0))
        # Drake checks q_s, then steps towards q2 until the first collision.
        steps = int(np.ceil(measure.distance() / self.checker.edge_step_size() - 1e-9))
        if alpha < 0:
            self.configurations_checked += 1
            return s, m
        if alpha >= 1:
            self.configurations_checked += 1 + steps
            return 1.0, delta
        self.configurations_checked += 2 + int(round(alpha * steps))
        # Drake's alpha is its last screened sample.
        return s + alpha * (1.0 - s), delta

    def _walk(self, q1: np.ndarray, q2: np.ndarray) -> float:
        """The certified fraction of q1 -> q2 walked on the screen, q1 screened.

        As Drake's MeasureEdgeCollisionFree on samples max_displacement of travel
        apart (each gap between two screened samples is certified), but the
        samples are all bounded by the sphere cover in one batch and only those it
        cannot clear by delta go to Drake's boolean check, in order, 8 at a time.
        """
        length = float(self.displacement_bound(q2 - q1))
        n = max(1, int(np.ceil(length / self.max_displacement - 1e-9)))
        t = np.arange(1, n + 1) / n
        # Chunks that double (16, 32, ...): an extension blocked early costs little.
        start, size = 0, SPHERE_MIN_BATCH
        while start < n:
            chunk = np.arange(start, min(start + size, n))
            Q = q1 + t[chunk, None] * (q2 - q1)
            bound = self._sphere_margins(Q, self.screen_margin)
            todo = np.flatnonzero(bound < self.screen_margin)
            # Drake's boolean check for the rest, in order, in batches of 8.
            for first in range(0, len(todo), 8):
                batch = todo[first : first + 8]
                screened = self.checker.CheckConfigsCollisionFree(
                    list(self.full_q(Q[batch])), parallelize=self._parallelism
                )
                self.configurations_checked += len(batch)
                if not all(screened):
                    k = int(chunk[batch[int(np.argmin(screened))]])
                    return 0.0 if k == 0 else float(t[k - 1])
            start, size = start + size, 2 * size
        return 1.0

    def _set_edge_step(self, dq: np.ndarray) -> None:
        """Sets Drake's Euclidean step so that each step's travel D <= 2 delta."""
        bound = float(self.displacement_bound(dq))
        if bound > 0:
            step = self.max_displacement * float(np.linalg.norm(dq)) / bound
            self.checker.set_edge_step_size(step)

    def tcp_pose_and_jacobian(self, q: np.ndarray) -> tuple[RigidTransform, np.ndarray]:
        """X_WTcp and the TCP's spatial velocity Jacobian w.r.t. the arm joints (6, 7).

        Rows are [angular; translational] velocity in the world frame.
        """
        context = self.checker.UpdatePositions(self.full_q(q))
        X_WTcp = self._plant.CalcRelativeTransform(
            context, self._plant.world_frame(), self._tcp
        )
        J = self._plant.CalcJacobianSpatialVelocity(
            context,
            JacobianWrtVariable.kV,
            self._tcp,
            np.zeros(3),
            self._plant.world_frame(),
            self._plant.world_frame(),
        )
        return X_WTcp, J[:, self._arm_v]

    def clearance_rows(
        self, q: np.ndarray, keep: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Rows asking the pairs with margins below ``keep`` to reach it (hand_retreat).

        Returns (A (K, 7), b (K,)): per pair whose margin at q is below ``keep`` m,
        the gradient of its signed distance in the arm joints (Drake's Jacobian,
        normalised) and how far its margin is below ``keep``, so that ``A dq = b``
        asks each of them to rise to ``keep`` to first order.
        """
        delta = self.screen_margin
        clearance = self.checker.CalcRobotClearance(self.full_q(q), keep - delta)
        margins = np.asarray(clearance.distances()) + delta
        if len(margins) == 0:
            return np.zeros((0, 7)), np.zeros(0)
        J = np.asarray(clearance.jacobians())[:, self._arm_v]
        norm = np.linalg.norm(J, axis=1)
        use = (margins < keep) & (norm > 1e-9)
        return J[use] / norm[use, None], (keep - margins[use])

    @property
    def arm_velocities(self) -> np.ndarray:
        """The arm joints' indices in the plant's velocities (7,)."""
        return self._arm_v

    def in_limits(self, q: np.ndarray) -> bool:
        """True iff q (7,) is within the Panda's joint limits."""
        return bool(np.all(q >= self.q_lower) and np.all(q <= self.q_upper))

    def colliding_pairs(self, q: np.ndarray) -> list[tuple[str, str, float]]:
        """(robot body, other body, signed distance m) of pairs inside their clearance.

        The distances are the bodies' real signed distances (negative: in
        penetration), closest first; a pair is listed only when its distance is
        below the clearance it must keep (``clearance`` with the environment,
        ``self_clearance`` between links).
        """
        delta = self.screen_margin
        clearance = self.checker.CalcRobotClearance(self.full_q(q), 2 * delta)
        closest: dict[tuple[str, str], float] = {}
        for robot, other, padded in zip(
            clearance.robot_indices(),
            clearance.other_indices(),
            clearance.distances(),
            strict=True,
        ):
            # Drake reports distances minus the pair's padding (clearance + delta),
            # one per geometry pair: keep each body pair's closest.
            padding = self.checker.GetPaddingBetween(robot, other)
            distance = float(padded) + padding
            if distance < padding - delta:
                key = (self._body_names[int(robot)], self._body_names[int(other)])
                closest[key] = min(closest.get(key, np.inf), distance)
        pairs = [(robot, other, d) for (robot, other), d in closest.items()]
        return sorted(pairs, key=lambda p: p[2])
