"""SphereBound: a vectorised lower bound on a batch of configurations' margins.

The Panda's collision geometry (capsules and boxes in models/panda/panda.urdf) is
covered by spheres computed from the shapes themselves when the checker is built
(``CoverShape``: a capsule by spheres along its axis, a box by a grid of spheres at
its cells' centres, each sphere containing its share of the shape), so there is no
stored sphere table to drift from the model. The spheres' centres of a batch of
configurations come from numpy forward kinematics of the arm's 7 revolute joints,
with the fixed transforms read from the plant; the obstacles are the scene's
collision geometries, read from Drake's scene graph: boxes, cylinders and spheres
with their exact signed distance functions, convex pieces (meshes) as the half-spaces
of their hulls (the largest plane distance is at most the true signed distance).

Because every robot geometry lies inside its spheres, a sphere's signed distance
minus its radius never exceeds the geometry's signed distance to anything, so

    bound(q) = min over checked pairs of (sphere distance - required clearance)

is a lower bound on the margin (collision_checker.py) of q: where it is at least
what a caller needs (the screen's delta), Drake's query is not needed. Pairs are those
Drake's checker checks (its filtered collision matrix) with its clearances (its
padding minus the screen margin). Written by hand: Drake has no batched sphere
queries, and one Drake check costs about 100 µs of CPU here against a few µs per
configuration in a numpy batch.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Mesh, Sphere
from pydrake.multibody.tree import BodyIndex
from scipy.spatial import ConvexHull

from w2s_drake.robot.panda import ARM_JOINTS

# How far a covering sphere may stick out of a capsule, m.
CAPSULE_EXCESS = 0.003
# Largest cell edge of the grid that covers a box, m.
BOX_CELL = 0.03
# Spheres per group (the coarse level's bounding spheres).
GROUP = 4


def CoverShape(shape) -> tuple[np.ndarray, np.ndarray]:
    """Spheres (centres (K, 3) in the shape's frame, radii (K,)) containing it, m."""
    if isinstance(shape, Sphere):
        return np.zeros((1, 3)), np.array([shape.radius()])
    if isinstance(shape, Capsule):
        # Centres spaced h along the axis: a point at radius <= r is within
        # sqrt(r^2 + (h/2)^2) of the nearest centre; the end caps are the end spheres.
        r, length = shape.radius(), shape.length()
        half_h = np.sqrt((r + CAPSULE_EXCESS) ** 2 - r**2)
        n = max(1, int(np.ceil(length / (2 * half_h))))
        z = np.linspace(-length / 2, length / 2, n + 1)
        h = length / n
        centres = np.column_stack([np.zeros_like(z), np.zeros_like(z), z])
        return centres, np.full(len(z), np.hypot(r, h / 2))
    if isinstance(shape, Box):
        size = np.array([shape.width(), shape.depth(), shape.height()])
        n = np.maximum(1, np.ceil(size / BOX_CELL - 1e-9)).astype(int)
        cell = size / n
        axes = [
            (np.arange(k) + 0.5) * c - s / 2
            for k, c, s in zip(n, cell, size, strict=True)
        ]
        centres = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
        return centres, np.full(len(centres), float(np.linalg.norm(cell)) / 2)
    if isinstance(shape, Cylinder):
        # Its bounding capsule's cover contains it.
        return CoverShape(Capsule(shape.radius(), shape.length()))
    raise ValueError(
        f"robot collision shape {type(shape).__name__} has no sphere cover; use "
        "spheres, capsules, cylinders or boxes"
    )


@dc.dataclass(frozen=True)
class RobotSpheres:
    """The spheres covering the robot, each fixed in one arm link ("carrier")."""

    # Carrier k of each sphere: 0 the base link (parent of joint 1), k the child of
    # arm joint k (S,).
    carrier: np.ndarray
    # Centre in the carrier's frame (S, 3), m, and radius (S,), m.
    p_LS: np.ndarray
    radius: np.ndarray
    # Plant body index of the geometry each sphere covers (S,).
    body: np.ndarray


class ArmKinematics:
    """Batched forward kinematics of the 8 carrier frames, numpy, from the plant."""

    def __init__(self, *, plant, context, instance):
        joints = [plant.GetJointByName(n, instance) for n in ARM_JOINTS]
        self.base = joints[0].parent_body()
        X_WB = plant.EvalBodyPoseInWorld(context, self.base)
        self.R_W0, self.p_W0 = X_WB.rotation().matrix(), X_WB.translation()
        # Per joint: X_{C(k-1) F} (previous carrier to the joint's F frame, through
        # any welds), its axis in F, and X_{M C(k)}.
        self.R_PF, self.p_PF, self.axis, self.R_MC, self.p_MC = [], [], [], [], []
        previous = self.base
        for joint in joints:
            if joint.type_name() != "revolute":
                raise ValueError(f"joint {joint.name()!r} is not revolute")
            X_WP = plant.CalcRelativeTransform(
                context, plant.world_frame(), previous.body_frame()
            )
            X_WF = plant.CalcRelativeTransform(
                context, plant.world_frame(), joint.frame_on_parent()
            )
            X_PF = X_WP.inverse() @ X_WF
            X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
            X_MC = X_CM.inverse()
            self.R_PF.append(X_PF.rotation().matrix())
            self.p_PF.append(X_PF.translation())
            self.axis.append(np.asarray(joint.revolute_axis(), dtype=float))
            self.R_MC.append(X_MC.rotation().matrix())
            self.p_MC.append(X_MC.translation())
            previous = joint.child_body()
        self.carriers = [self.base] + [j.child_body() for j in joints]
        self._K = []
        for a in self.axis:
            K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            self._K.append((K, K @ K))

    def poses(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World rotations (N, 8, 3, 3) and positions (N, 8, 3) of the carriers.

        Per joint: M = X_WF Rot(axis, q) (Rodrigues, I + s K + (1 - c) K^2), the
        carrier X_WF Rot X_MC and the next joint's frame X_WF Rot X_MC X_PF', each
        product with a constant transform one matrix product over the batch.
        """
        Q = np.atleast_2d(Q)
        n = len(Q)
        R = np.empty((n, 8, 3, 3))
        p = np.empty((n, 8, 3))
        R[:, 0], p[:, 0] = self.R_W0, self.p_W0
        R_WF = np.broadcast_to(self.R_W0 @ self.R_PF[0], (n, 3, 3))
        p_WF = np.broadcast_to(self.p_W0 + self.R_W0 @ self.p_PF[0], (n, 3))
        for k in range(7):
            K, K2 = self._K[k]
            c, s = np.cos(Q[:, k]), np.sin(Q[:, k])
            flat = R_WF.reshape(-1, 3)
            R_WM = (
                R_WF
                + s[:, None, None] * (flat @ K).reshape(n, 3, 3)
                + (1 - c)[:, None, None] * (flat @ K2).reshape(n, 3, 3)
            )
            flat = R_WM.reshape(-1, 3)
            R[:, k + 1] = (flat @ self.R_MC[k]).reshape(n, 3, 3)
            p[:, k + 1] = p_WF + (flat @ self.p_MC[k]).reshape(n, 3)
            if k < 6:
                # The next joint's F frame: X_{C_k F'} = X_PF of joint k + 1.
                R_next = R[:, k + 1].reshape(-1, 3)
                p_WF = p[:, k + 1] + (R_next @ self.p_PF[k + 1]).reshape(n, 3)
                R_WF = (R_next @ self.R_PF[k + 1]).reshape(n, 3, 3)
        return R, p


class SphereBound:
    """Lower bounds on margins from the robot's spheres (module docstring).

    Built on a SceneGraphCollisionChecker whose plant is the robot and a static
    scene; robot bodies' spheres ride on the arm links (at the default finger
    positions of ``q_template``), everything else is an obstacle where it stands.
    """

    def __init__(self, *, checker, instance, q_template: np.ndarray, offset: float):
        """``offset``: a pair's clearance is Drake's padding for it minus this, m."""
        plant = checker.plant()
        context = plant.CreateDefaultContext()
        plant.SetPositions(context, q_template)
        inspector = checker.model().scene_graph().model_inspector()
        self.kinematics = ArmKinematics(plant=plant, context=context, instance=instance)
        carriers = {int(b.index()): k for k, b in enumerate(self.kinematics.carriers)}
        spheres = {"carrier": [], "p_LS": [], "radius": [], "body": []}
        obstacles: dict[str, list] = {kind: [] for kind in _KINDS}
        groups: list[np.ndarray] = []
        for b in range(plant.num_bodies()):
            body = plant.get_body(BodyIndex(b))
            X_WB = plant.EvalBodyPoseInWorld(context, body)
            for g in plant.GetCollisionGeometriesForBody(body):
                shape, X_WG = inspector.GetShape(g), X_WB @ inspector.GetPoseInFrame(g)
                if not checker.IsPartOfRobot(body):
                    _add_obstacle(obstacles, shape, X_WG, b)
                    continue
                k = carrier_index(plant, body, carriers)
                X_LG = (
                    plant.EvalBodyPoseInWorld(
                        context, self.kinematics.carriers[k]
                    ).inverse()
                    @ X_WG
                )
                centres, radii = CoverShape(shape)
                spheres["carrier"].append(np.full(len(radii), k))
                spheres["p_LS"].append(
                    centres @ X_LG.rotation().matrix().T + X_LG.translation()
                )
                spheres["radius"].append(radii)
                spheres["body"].append(np.full(len(radii), b))
                # Groups of up to GROUP consecutive spheres of one geometry.
                first = sum(len(r) for r in spheres["radius"][:-1])
                groups.extend(
                    np.arange(first + k, first + min(k + GROUP, len(radii)))
                    for k in range(0, len(radii), GROUP)
                )
        self.spheres = RobotSpheres(
            **{k: np.concatenate(v) for k, v in spheres.items()}
        )
        s = self.spheres
        bodies = [plant.get_body(BodyIndex(int(b))) for b in range(plant.num_bodies())]

        def clearance(a: int, b: int) -> float:
            """A pair's required clearance, m; -inf where Drake does not check it."""
            if checker.IsCollisionFilteredBetween(bodies[a], bodies[b]):
                return -np.inf
            return checker.GetPaddingBetween(bodies[a], bodies[b]) - offset

        # Groups of spheres, each with a bounding sphere (the coarse level), and
        # the body each belongs to.
        self._members = groups
        self.bodies = np.array([int(s.body[m[0]]) for m in groups])
        self._group_of = np.empty(len(s.radius), dtype=int)
        for g, m in enumerate(groups):
            self._group_of[m] = g
        centre, radius, carrier = [], [], []
        for m in self._members:
            c = s.p_LS[m].mean(axis=0)
            centre.append(c)
            radius.append(
                float((np.linalg.norm(s.p_LS[m] - c, axis=1) + s.radius[m]).max())
            )
            carrier.append(int(s.carrier[m[0]]))
        self._coarse = RobotSpheres(
            carrier=np.array(carrier),
            p_LS=np.array(centre),
            radius=np.array(radius),
            body=self.bodies,
        )
        # Robot-environment, per kind: (A, b) with p_G = p_W @ A - b giving every
        # obstacle frame's coordinates at once (coordinate-major: x of all
        # obstacles, then y, then z), the shape data, and the required clearance of
        # each robot body with each obstacle (B, O).
        self._env = {}
        for kind, items in obstacles.items():
            if not items:
                continue
            R_GW = np.array([it[0] for it in items])
            p_WG = np.array([it[1] for it in items])
            if kind == "convex":
                faces = max(len(it[2]) for it in items)
                # Pad with repeats of a face (the max over faces is unchanged).
                data = np.array(
                    [
                        np.vstack([it[2]] + [it[2][-1:]] * (faces - len(it[2])))
                        for it in items
                    ]
                )
            else:
                data = np.array([it[2] for it in items])
            required = np.array(
                [[clearance(int(a), it[3]) for it in items] for a in self.bodies]
            )
            A = R_GW.transpose(2, 1, 0).reshape(3, -1)
            b = np.einsum("oij,oj->io", R_GW, p_WG).reshape(-1)
            self._env[kind] = (A, b, data, required, R_GW, p_WG)
        self.num_obstacles = sum(len(v[2]) for v in self._env.values())
        # Robot-robot: the checked body pairs, each with its sphere pairs.
        coarse_r = self._coarse.radius
        self._self = []
        for u in range(len(self.bodies)):
            for v in range(u + 1, len(self.bodies)):
                if self.bodies[u] == self.bodies[v]:
                    continue
                req = clearance(int(self.bodies[u]), int(self.bodies[v]))
                if np.isfinite(req):
                    i, j = np.meshgrid(
                        self._members[u], self._members[v], indexing="ij"
                    )
                    i, j = i.ravel(), j.ravel()
                    self._self.append(
                        (u, v, req, i, j, req + s.radius[i] + s.radius[j])
                    )
        self._self_coarse = (
            np.array([t[0] for t in self._self], dtype=int),
            np.array([t[1] for t in self._self], dtype=int),
            np.array(
                [t[2] + coarse_r[t[0]] + coarse_r[t[1]] for t in self._self],
                dtype=float,
            ),
        )

    def centres(self, Q: np.ndarray, spheres: RobotSpheres | None = None) -> np.ndarray:
        """World positions of the spheres' centres (N, S, 3), m."""
        spheres = self.spheres if spheres is None else spheres
        R, p = self.kinematics.poses(Q)
        R_s, p_s = R[:, spheres.carrier], p[:, spheres.carrier]
        return np.einsum("nsij,sj->nsi", R_s, spheres.p_LS) + p_s

    def margins(self, Q: np.ndarray, *, cap: float = 0.05) -> np.ndarray:
        """Lower bounds of the margins of Q (N, 7), m (where positive; inf: none).

        Bodies (and body pairs) whose bounding sphere keeps ``cap`` beyond its
        clearance in every configuration of the batch are bounded by that sphere
        alone; the others by their spheres. Where the result is positive the
        robot's geometry lies inside spheres that keep it, so it is a lower bound of
        the margin; where it is not (penetration) it only says so.
        """
        Q = np.atleast_2d(Q)
        n = len(Q)
        R, p = self.kinematics.poses(Q)
        coarse, fine = self._coarse, self.spheres
        C_body = np.einsum("nbij,bj->nbi", R[:, coarse.carrier], coarse.p_LS)
        C_body += p[:, coarse.carrier]
        # Coarse terms: each body's bounding sphere against each obstacle (N, B, O),
        # and the (body, obstacle) pairs that need the fine level.
        bound = np.full(n, np.inf)
        candidates = {}
        needed = np.zeros(len(self.bodies), dtype=bool)
        for kind, (A, b, data, required, _, _) in self._env.items():
            G = (C_body.reshape(-1, 3) @ A - b).reshape(n * len(self.bodies), 3, -1)
            d = _sdf(kind, G[:, 0], G[:, 1], G[:, 2], data)
            d = d.reshape(n, len(self.bodies), -1) - coarse.radius[None, :, None]
            d -= required[None]
            close = d.min(axis=0) < cap  # (B, O)
            if (~close).any():
                bound = np.minimum(
                    bound, np.where(close[None], np.inf, d).min(axis=(1, 2))
                )
            if close.any():
                candidates[kind] = close
                needed |= close.any(axis=1)
        pairs = []
        if len(self._self):
            U, V, req = self._self_coarse
            d = np.sqrt(((C_body[:, U] - C_body[:, V]) ** 2).sum(axis=-1)) - req
            near = d.min(axis=0) < cap
            if (~near).any():
                bound = np.minimum(bound, d[:, ~near].min(axis=1))
            for k in np.flatnonzero(near):
                pairs.append(self._self[k][3:])
            needed[U[near]] = True
            needed[V[near]] = True
        if not needed.any():
            return bound
        # The fine level: the spheres of the bodies that need it.
        rows = np.concatenate([self._members[k] for k in np.flatnonzero(needed)])
        carrier = fine.carrier[rows]
        C_all = np.empty((n, len(fine.radius), 3))
        C_all[:, rows] = (
            np.einsum("nsij,sj->nsi", R[:, carrier], fine.p_LS[rows]) + p[:, carrier]
        )
        body_row = self._group_of
        for kind, close in candidates.items():
            _, _, data, required, R_GW, p_WG = self._env[kind]
            si, oi = np.nonzero(close[body_row])  # (sphere, obstacle) pairs
            D = C_all[:, si] - p_WG[oi]
            G = np.einsum("pij,npj->inp", R_GW[oi], D)
            d = _sdf(kind, G[0], G[1], G[2], data[oi])
            d -= fine.radius[si] + required[body_row[si], oi]
            bound = np.minimum(bound, d.min(axis=1))
        if pairs:
            i = np.concatenate([q[0] for q in pairs])
            j = np.concatenate([q[1] for q in pairs])
            required = np.concatenate([q[2] for q in pairs])
            X = C_all.transpose(2, 0, 1)  # Coordinate-major: (3, N, S).
            dx, dy, dz = (
                X[0][:, i] - X[0][:, j],
                X[1][:, i] - X[1][:, j],
                X[2][:, i] - X[2][:, j],
            )
            d = np.sqrt(dx * dx + dy * dy + dz * dz) - required
            bound = np.minimum(bound, d.min(axis=1))
        return bound


_KINDS = ("box", "cylinder", "capsule", "sphere", "convex")


def carrier_index(plant, body, carriers: dict[int, int]) -> int:
    """The carrier (ArmKinematics.carriers) a robot body is rigidly attached to.

    Walks to the world through the body's inboard joints, stopping at the first
    arm link; every joint passed on the way must hold still (welds, the fingers).
    """
    walk = body
    while int(walk.index()) not in carriers:
        joints = [
            plant.get_joint(j)
            for j in plant.GetJointIndices(walk.model_instance())
            if plant.get_joint(j).child_body().index() == walk.index()
        ]
        if not joints:
            raise ValueError(f"robot body {body.name()!r} is not on the Panda's arm")
        walk = joints[0].parent_body()
    return carriers[int(walk.index())]


def _add_obstacle(obstacles: dict[str, list], shape, X_WG, body: int) -> None:
    """Appends one scene geometry (R_GW, p_WG, its shape data, body)."""
    R_GW, p_WG = X_WG.rotation().matrix().T, X_WG.translation()
    if isinstance(shape, Box):
        item = ("box", np.array(shape.size()) / 2)
    elif isinstance(shape, Cylinder):
        item = ("cylinder", np.array([shape.radius(), shape.length() / 2]))
    elif isinstance(shape, Capsule):
        item = ("capsule", np.array([shape.radius(), shape.length() / 2]))
    elif isinstance(shape, Sphere):
        item = ("sphere", np.array([shape.radius()]))
    elif isinstance(shape, (Convex, Mesh)):
        # Drake collides a mesh as its convex hull: its half-spaces n . p + e <= 0.
        hull = shape.GetConvexHull()
        vertices = np.array([hull.vertex(i) for i in range(hull.num_vertices())])
        item = ("convex", ConvexHull(vertices).equations)
    else:
        raise ValueError(
            f"scene collision shape {type(shape).__name__} has no sphere-bound "
            "distance; use boxes, cylinders, capsules, spheres or meshes"
        )
    obstacles[item[0]].append((R_GW, p_WG, item[1], body))


def _sdf(kind: str, x, y, z, data) -> np.ndarray:
    """Signed distances of points (x, y, z in each obstacle's frame) to obstacles.

    Coordinates are separate arrays (..., O) (numpy is fastest on large
    elementwise operations), ``data`` (O, k) the obstacles' shape data.
    """
    if kind == "box":
        qx = np.abs(x) - data[:, 0]
        qy = np.abs(y) - data[:, 1]
        qz = np.abs(z) - data[:, 2]
        outside = np.sqrt(
            np.maximum(qx, 0) ** 2 + np.maximum(qy, 0) ** 2 + np.maximum(qz, 0) ** 2
        )
        return outside + np.minimum(np.maximum(np.maximum(qx, qy), qz), 0)
    if kind == "cylinder":
        qr, qz = np.sqrt(x * x + y * y) - data[:, 0], np.abs(z) - data[:, 1]
        outside = np.sqrt(np.maximum(qr, 0) ** 2 + np.maximum(qz, 0) ** 2)
        return outside + np.minimum(np.maximum(qr, qz), 0)
    if kind == "capsule":
        dz = np.abs(z) - np.minimum(np.abs(z), data[:, 1])
        return np.sqrt(x * x + y * y + dz * dz) - data[:, 0]
    if kind == "sphere":
        return np.sqrt(x * x + y * y + z * z) - data[:, 0]
    # Convex: max_f (n_f . p + e_f), the true signed distance inside, at most it
    # outside (data (O, F, 4)).
    planes = (
        x[..., None] * data[:, :, 0]
        + y[..., None] * data[:, :, 1]
        + z[..., None] * data[:, :, 2]
        + data[:, :, 3]
    )
    return planes.max(axis=-1)
