"""LocalReach: configuration-dependent bounds of how fast the robot's points move.

A joint step dq moves a robot point p at most ``sum_i |dq_i| dist(p, axis_i)``
(p's velocity is ``sum_i dq_i omega_i x (p - o_i)`` over the joints inboard of it).
collision_checker.py bounds dist(p, axis_i) by a constant R_i valid in every
configuration (the arm stretched out); in most configurations the geometry outboard
of joint i is much closer to its axis (a folded arm, the wrist near joint 5's axis).
This module bounds it at given configurations:

    r_i(q) = max over the spheres covering the robot outboard of joint i of
             (distance of the sphere's centre from axis i) + radius,

with the sphere cover of sphere_model.py (every robot collision geometry lies inside
its spheres, so r_i(q) >= dist(p, axis_i) for every robot point p outboard of joint
i). Along a motion, dist(p, axis_i) changes only through the joints outboard of i
(the joints inboard move p and the axis together, joint i turns p about it), so it is
Lipschitz in the joint step with constant ``c_i = sum_{j > i} R_j |dq_j|``: on a
straight edge q1 -> q2 (parameter s in [0, 1], step dq) with r1 = r(q1), r2 = r(q2),

    dist(p, axis_i) <= f_i(s) = min(R_i, r1_i + c_i s, r2_i + c_i (1 - s)),

so no point moves farther between s0 and s1 than the integral of
``sum_i |dq_i| f_i`` over [s0, s1] (edge_certificate.StraightMotion). The same
bound holds for the outboard link of a pair of robot links seen from the inboard
one. Near the edge's ends this is about half the configuration-independent bound;
in the middle of a long edge it grows back to it. Written by hand (Drake has no
batched bound of point velocities), in numpy: one call per edge (its two ends).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import BodyIndex

from w2s_drake.planning.sphere_model import ArmKinematics, CoverShape, carrier_index
from w2s_drake.robot.panda import ARM_JOINTS


class LocalReach:
    """r_i(q) (module docstring) of a batch of configurations, from a sphere cover.

    Built on a SceneGraphCollisionChecker of the robot (and any scene), with the
    fingers (and any other robot joint that is not an arm joint) held at
    ``q_template``.
    """

    def __init__(self, *, checker, instance, q_template: np.ndarray):
        plant = checker.plant()
        context = plant.CreateDefaultContext()
        plant.SetPositions(context, q_template)
        inspector = checker.model().scene_graph().model_inspector()
        self.kinematics = ArmKinematics(plant=plant, context=context, instance=instance)
        carriers = {int(b.index()): k for k, b in enumerate(self.kinematics.carriers)}
        carrier, p_LS, radius = [], [], []
        for b in range(plant.num_bodies()):
            body = plant.get_body(BodyIndex(b))
            if not checker.IsPartOfRobot(body):
                continue
            X_WB = plant.EvalBodyPoseInWorld(context, body)
            for g in plant.GetCollisionGeometriesForBody(body):
                k = carrier_index(plant, body, carriers)
                X_WL = plant.EvalBodyPoseInWorld(context, self.kinematics.carriers[k])
                X_LG = X_WL.inverse() @ X_WB @ inspector.GetPoseInFrame(g)
                centres, radii = CoverShape(inspector.GetShape(g))
                carrier.append(np.full(len(radii), k))
                p_LS.append(centres @ X_LG.rotation().matrix().T + X_LG.translation())
                radius.append(radii)
        if not carrier:
            raise ValueError("the robot has no collision geometry")
        self._carrier = np.concatenate(carrier)
        self._p_LS = np.concatenate(p_LS)
        self._radius = np.concatenate(radius)
        # Joint k's axis in its child link (carrier k + 1): origin and direction.
        self._o_C, self._u_C = [], []
        for name in ARM_JOINTS:
            joint = plant.GetJointByName(name, instance)
            X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
            self._o_C.append(X_CM.translation())
            self._u_C.append(X_CM.rotation().matrix() @ joint.revolute_axis())
        self._o_C, self._u_C = np.array(self._o_C), np.array(self._u_C)
        kin = self.kinematics

        def T(R, p):
            X = np.eye(4)
            X[:3, :3], X[:3, 3] = R, p
            return X

        self._T_W0 = T(kin.R_W0, kin.p_W0)
        self._T_PF = [T(R, p) for R, p in zip(kin.R_PF, kin.p_PF, strict=True)]
        self._T_MC = [T(R, p) for R, p in zip(kin.R_MC, kin.p_MC, strict=True)]
        self._I4 = np.eye(4)
        self._K4 = []
        for a in kin.axis:
            K = np.zeros((4, 4))
            K[:3, :3] = [[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]]
            self._K4.append((K, K @ K))
        # Spheres outboard of joint k: those on carriers k + 1 .. 7 (7, S).
        self._outboard = self._carrier[None, :] >= np.arange(1, 8)[:, None]

    def _poses(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The 8 carriers' world rotations (N, 8, 3, 3) and positions (N, 8, 3).

        As ArmKinematics.poses, with 4 x 4 transforms: about half as many numpy
        calls, which is what a small batch costs.
        """
        n = len(Q)
        T = np.empty((n, 8, 4, 4))
        T[:, 0] = self._T_W0
        F = np.broadcast_to(self._T_W0 @ self._T_PF[0], (n, 4, 4))
        c, s = np.cos(Q), np.sin(Q)
        for k in range(7):
            K, K2 = self._K4[k]
            rot = self._I4 + s[:, k, None, None] * K + (1 - c[:, k, None, None]) * K2
            T[:, k + 1] = F @ rot @ self._T_MC[k]
            if k < 6:
                F = T[:, k + 1] @ self._T_PF[k + 1]
        return T[:, :, :3, :3], T[:, :, :3, 3]

    def __call__(self, Q: np.ndarray) -> np.ndarray:
        """r (N, 7): bounds of every robot point's distance from each arm axis, m."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        R, p = self._poses(Q)
        c = np.einsum("nsij,sj->nsi", R[:, self._carrier], self._p_LS)
        c += p[:, self._carrier]
        # All 7 axes at once: origins and directions (N, 7, 3), then every sphere's
        # offset from every axis (N, 7, S, 3).
        o = p[:, 1:] + np.einsum("nkij,kj->nki", R[:, 1:], self._o_C)
        u = np.einsum("nkij,kj->nki", R[:, 1:], self._u_C)
        d = c[:, None] - o[:, :, None]
        along = np.einsum("nksi,nki->nks", d, u)
        off = np.sqrt(np.maximum(np.einsum("nksi,nksi->nks", d, d) - along**2, 0.0))
        return np.where(self._outboard, off + self._radius, 0.0).max(axis=2)
