"""PandaCollisionChecker: Drake's SceneGraphCollisionChecker, in the 7 arm joints.

The checker's plant holds the Panda and the scene (MakePlanningDiagram: the objects
welded where they stand), so Drake's configurations are the plant's 9 positions (arm
and fingers). Planning happens in the 7 arm joints: this adapter writes them into a
template q whose fingers are held at a fixed opening. It also works on any diagram
with a Panda (free bodies then stay at their default poses).

Edge resolution. Every point of the robot moves at most ``D(dq) = sum_i R_i |dq_i|``
for a joint-space step dq, where R_i bounds the distance of any robot collision
geometry outboard of joint i from that joint's axis (computed from the model below,
valid in every configuration, by the triangle inequality along the chain). The
checker inflates robot geometry by the clearance p, so a geometry of half thickness r
collides whenever its core comes within r + p of an obstacle. Two consecutive checked
configurations of an edge both free, with an obstacle of thickness t between them,
means the core jumped from more than r + p on one side to more than r + p on the
other: a displacement larger than t + 2 (r + p). So checking each edge at
configurations whose displacement bound D stays below

    max_displacement = t_min + 2 (r_min + p)   [m]

lets no robot geometry pass through an obstacle at least t_min thick
(t_min = PlannerConfig.min_obstacle_thickness, r_min = the thinnest robot collision
geometry's half thickness). Self collisions are the same argument with the other
link as the obstacle (t = 2 r_min, padding PlannerConfig.self_clearance); the bound is
the smaller of the two. Each edge q1 -> q2 is therefore checked at the Euclidean step
``max_displacement * |q2 - q1| / D(q2 - q1)`` (set on Drake's checker per call);
``edge_step = max_displacement / |R|_2`` is the worst case over directions. For the
Panda model |R|_2 ~ 2.1 m/rad and r_min ~ 9 mm, so the defaults (t_min = 1 cm,
p = 1 cm, no self padding) give max_displacement = 3.6 cm and edge_step ~0.017 rad.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.common import Parallelism
from pydrake.geometry import Box, Capsule, Cylinder, Ellipsoid, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, JacobianWrtVariable, JointIndex
from pydrake.planning import (
    RobotDiagram,
    SceneGraphCollisionChecker,
)

from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.robot.panda import (
    ARM_JOINTS,
    FINGER_JOINTS,
    Q_LOWER,
    Q_UPPER,
    PandaModel,
    arm_joint_indices,
)
from w2s_drake.scenes.spec import SceneSpec
from w2s_drake.station.station import MakeRobotDiagram


@dc.dataclass(frozen=True)
class RobotGeometryBounds:
    """Configuration-independent size bounds of the robot's collision geometry."""

    # R_i: max distance of robot collision geometry outboard of arm joint i from
    # the joint's axis, m (7,).
    joint_reach: np.ndarray
    # Half the thickness of the thinnest robot collision geometry, m.
    min_radius: float

    @property
    def reach_norm(self) -> float:
        """||R||_2: metres of robot-point motion per radian of joint-space step."""
        return float(np.linalg.norm(self.joint_reach))


def MakePlanningDiagram(*, scene: SceneSpec | None) -> tuple[RobotDiagram, PandaModel]:
    """A finalised RobotDiagram of the Panda and the scene, every object welded.

    The planner treats the scene as static, so free objects are welded to the world
    at their poses X_WO: configurations are then the Panda's 9 positions only, and
    Drake's checker never interpolates free-body quaternions (its construction-time
    self test of the interpolation compares them exactly and fails on some poses).
    """
    return MakeRobotDiagram(scene=scene, time_step=0.0, static_objects=True)


class PandaCollisionChecker:
    """Collision queries on the 7 Panda arm joints, with counters.

    Wraps Drake's SceneGraphCollisionChecker (which it owns, with the diagram).
    Configurations are arrays of shape (7,) (one) or (N, 7) (a batch), radians.
    """

    def __init__(
        self, *, diagram: RobotDiagram, panda: PandaModel, config: PlannerConfig
    ):
        plant = diagram.plant()
        inspector = diagram.scene_graph().model_inspector()
        self.config = config
        self.bounds = CalcRobotGeometryBounds(
            plant=plant, inspector=inspector, panda=panda
        )
        # The largest robot-point displacement between two configurations checked
        # along an edge (m), and the worst-case joint step (rad); the module
        # docstring says why no obstacle at least t_min thick is stepped over.
        r_min = self.bounds.min_radius
        step_env = config.min_obstacle_thickness + 2 * (r_min + config.clearance)
        step_self = 2 * r_min + 2 * (r_min + config.self_clearance)
        self.max_displacement = min(step_env, step_self)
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
        self.checker = SceneGraphCollisionChecker(
            model=diagram,
            robot_model_instances=[panda.instance],
            edge_step_size=self.edge_step,
            env_collision_padding=config.clearance,
            self_collision_padding=config.self_clearance,
            implicit_context_parallelism=Parallelism(config.num_threads),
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
        self.reset_counters()

    # --- adapter -----------------------------------------------------------------
    def full_q(self, q: np.ndarray) -> np.ndarray:
        """The plant's full q for arm joints q: (7,) -> (nq,), (N, 7) -> (N, nq)."""
        q = np.asarray(q, dtype=float)
        out = np.broadcast_to(self._q_template, q.shape[:-1] + self._q_template.shape)
        out = out.copy()
        out[..., self._arm] = q
        return out

    def reset_counters(self) -> None:
        """Zeroes the counters.

        ``config_checks`` and ``edge_checks`` count queries (single or batched
        configurations, edges); ``configurations_checked`` counts the configurations
        Drake evaluated, edges' interiors included.
        """
        self.config_checks = 0
        self.edge_checks = 0
        self.configurations_checked = 0

    # --- queries -----------------------------------------------------------------
    def check_config(self, q: np.ndarray) -> bool:
        """True iff q (7,) is collision free (clearance included)."""
        self.config_checks += 1
        self.configurations_checked += 1
        return bool(self.checker.CheckConfigCollisionFree(self.full_q(q)))

    def check_configs(self, Q: np.ndarray) -> np.ndarray:
        """Batched: a bool array (N,), True where Q[k] is collision free."""
        Q = np.atleast_2d(Q)
        self.config_checks += len(Q)
        self.configurations_checked += len(Q)
        full = list(self.full_q(Q))
        return np.array(
            self.checker.CheckConfigsCollisionFree(full, parallelize=self._parallelism),
            dtype=bool,
        )

    def displacement_bound(self, dq: np.ndarray) -> np.ndarray:
        """D(dq) = sum_i R_i |dq_i|: how far any robot point can move, m."""
        return np.abs(dq) @ self.bounds.joint_reach

    def _set_edge_step(self, dQ: np.ndarray) -> None:
        """Sets Drake's step for edges dQ (N, 7) so each meets max_displacement."""
        dQ = np.atleast_2d(dQ)
        bound = self.displacement_bound(dQ)
        moving = bound > 0
        if not moving.any():
            return
        steps = np.linalg.norm(dQ[moving], axis=1) / bound[moving]
        self.checker.set_edge_step_size(self.max_displacement * float(steps.min()))

    def check_edge(
        self, q1: np.ndarray, q2: np.ndarray, *, ends_free: bool = False
    ) -> bool:
        """True iff the straight joint-space edge q1 -> q2 is free (module docstring).

        The edge's configurations (at most max_displacement apart) are checked in
        bisection order, in batches that double in size: a blocked edge is usually
        found in the first batches wherever along it the obstacle is, while Drake's
        own edge check walks from q1 (costly for a long edge blocked near q2, as
        greedy shortcutting meets all the time).

        Args:
            ends_free: q1 and q2 are already known to be free (path waypoints): only
                the interior configurations are checked.
        """
        self.edge_checks += 1
        q1, q2 = np.asarray(q1, dtype=float), np.asarray(q2, dtype=float)
        n = max(
            1, int(np.ceil(self.displacement_bound(q2 - q1) / self.max_displacement))
        )
        s = _bisection_order(n)
        start, size = (2, 4) if ends_free else (0, 4)
        while start < len(s):
            batch = s[start : start + size]
            Q = q1 + batch[:, None] * (q2 - q1)
            free = self.checker.CheckConfigsCollisionFree(
                list(self.full_q(Q)), parallelize=self._parallelism
            )
            self.configurations_checked += len(batch)
            if not all(free):
                return False
            start, size = start + size, 2 * size
        return True

    def check_edges(self, Q1: np.ndarray, Q2: np.ndarray) -> np.ndarray:
        """Edges Q1[k] -> Q2[k] (each as check_edge): a bool array (N,)."""
        Q1, Q2 = np.atleast_2d(Q1), np.atleast_2d(Q2)
        return np.array([self.check_edge(a, b) for a, b in zip(Q1, Q2, strict=True)])

    def measure_edge(self, q1: np.ndarray, q2: np.ndarray) -> float:
        """The free fraction alpha of q1 -> q2 (1: all free; -1: q1 in collision).

        q1 + alpha (q2 - q1) is the furthest configuration reachable from q1 along
        the edge whose edge from q1 is free (Drake interpolates linearly here).
        """
        self.edge_checks += 1
        self._set_edge_step(np.asarray(q2) - q1)
        measure = self.checker.MeasureEdgeCollisionFree(
            self.full_q(q1), self.full_q(q2)
        )
        alpha = float(measure.alpha_or(-1.0))
        # Drake checks q1, then steps towards q2 until the first collision.
        steps = int(np.ceil(measure.distance() / self.checker.edge_step_size() - 1e-9))
        if alpha < 0:
            self.configurations_checked += 1
        elif alpha >= 1:
            self.configurations_checked += 1 + steps
        else:
            self.configurations_checked += 2 + int(round(alpha * steps))
        return alpha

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

    def in_limits(self, q: np.ndarray) -> bool:
        """True iff q (7,) is within the Panda's joint limits."""
        return bool(np.all(q >= self.q_lower) and np.all(q <= self.q_upper))

    def colliding_pairs(self, q: np.ndarray) -> list[tuple[str, str, float]]:
        """(robot body, other body, signed distance m) closer than the clearance."""
        influence = max(self.config.clearance, self.config.self_clearance) + 1e-6
        clearance = self.checker.CalcRobotClearance(self.full_q(q), influence)
        pairs = []
        for robot, other, distance, kind in zip(
            clearance.robot_indices(),
            clearance.other_indices(),
            clearance.distances(),
            clearance.collision_types(),
            strict=True,
        ):
            padding = (
                self.config.self_clearance
                if "Self" in str(kind)
                else self.config.clearance
            )
            if distance < padding:
                pairs.append(
                    (
                        self._body_names[int(robot)],
                        self._body_names[int(other)],
                        distance,
                    )
                )
        return sorted(pairs, key=lambda p: p[2])


def _bisection_order(n: int) -> np.ndarray:
    """Fractions 0, 1, then k/n for k = 1..n-1 in coarse-to-fine (bisection) order."""
    if n <= 1:
        return np.array([0.0, 1.0])
    k = np.arange(1, n)
    # Order interior samples by the number of trailing bisection levels: sort by the
    # bit-reversed index on the next power of two.
    bits = int(np.ceil(np.log2(n)))
    scaled = np.floor(k / n * (1 << bits)).astype(np.int64)
    reversed_bits = np.zeros_like(scaled)
    for b in range(bits):
        reversed_bits |= ((scaled >> b) & 1) << (bits - 1 - b)
    order = k[np.argsort(reversed_bits, kind="stable")]
    return np.concatenate([[0.0, 1.0], order / n])


def CalcRobotGeometryBounds(
    *, plant: MultibodyPlant, inspector, panda: PandaModel
) -> RobotGeometryBounds:
    """Bounds the robot's collision geometry for the edge step (module docstring).

    R_i sums, along the chain from arm joint i to each outboard body, the offsets
    of the joint frames from the body origins (plus the travel of prismatic joints),
    then adds the farthest extent of that body's collision geometry from its origin.
    """
    # For every body, the joints that have it as parent.
    children: dict[int, list] = {}
    for j in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(j))
        children.setdefault(int(joint.parent_body().index()), []).append(joint)
    radii = []
    extents: dict[int, float] = {}
    for b in plant.GetBodyIndices(panda.instance):
        body = plant.get_body(b)
        extent = 0.0
        for g in plant.GetCollisionGeometriesForBody(body):
            p_BG = inspector.GetPoseInFrame(g).translation()
            bounding, thinnest = _shape_sizes(inspector.GetShape(g))
            extent = max(extent, float(np.linalg.norm(p_BG)) + bounding)
            radii.append(thinnest)
        extents[int(b)] = extent
    if not radii:
        raise ValueError("the Panda model has no collision geometry")
    reach = []
    for name in ARM_JOINTS:
        joint = plant.GetJointByName(name, panda.instance)
        child = joint.child_body()
        p_CJ = float(
            np.linalg.norm(
                joint.frame_on_child().GetFixedPoseInBodyFrame().translation()
            )
        )
        # Depth-first over the outboard bodies: distance bound from the joint origin.
        stack, best = [(child, p_CJ)], 0.0
        while stack:
            body, d = stack.pop()
            best = max(best, d + extents.get(int(body.index()), 0.0))
            for j in children.get(int(body.index()), []):
                hop = np.linalg.norm(
                    j.frame_on_parent().GetFixedPoseInBodyFrame().translation()
                ) + np.linalg.norm(
                    j.frame_on_child().GetFixedPoseInBodyFrame().translation()
                )
                hop += _joint_travel(j)
                stack.append((j.child_body(), d + float(hop)))
        reach.append(best)
    return RobotGeometryBounds(joint_reach=np.array(reach), min_radius=min(radii))


def _joint_travel(joint) -> float:
    """Largest offset between a joint's two frames' origins, m."""
    kind = joint.type_name()
    if kind in ("revolute", "continuous"):
        return 0.0
    if kind == "prismatic":
        return float(
            max(
                abs(joint.position_lower_limits()[0]),
                abs(joint.position_upper_limits()[0]),
            )
        )
    if kind == "weld":
        return float(np.linalg.norm(joint.X_FM().translation()))
    raise ValueError(f"joint {joint.name()!r}: type {kind!r} is not supported")


def _shape_sizes(shape) -> tuple[float, float]:
    """(bounding radius about the geometry origin, half the thinnest extent), m."""
    if isinstance(shape, Sphere):
        return shape.radius(), shape.radius()
    if isinstance(shape, Capsule):
        return shape.length() / 2 + shape.radius(), shape.radius()
    if isinstance(shape, Cylinder):
        r, h = shape.radius(), shape.length() / 2
        return float(np.hypot(r, h)), min(r, h)
    if isinstance(shape, Box):
        half = np.array([shape.width(), shape.depth(), shape.height()]) / 2
        return float(np.linalg.norm(half)), float(half.min())
    if isinstance(shape, Ellipsoid):
        axes = [shape.a(), shape.b(), shape.c()]
        return max(axes), min(axes)
    raise ValueError(
        f"robot collision shape {type(shape).__name__} is not supported for the edge "
        "step bound; use spheres, capsules, cylinders, boxes or ellipsoids"
    )
