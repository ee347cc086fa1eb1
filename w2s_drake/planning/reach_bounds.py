"""Configuration-independent reach bounds R_i of the Panda's collision geometry.

For each arm joint i, R_i bounds how far any robot collision geometry outboard of
joint i can be from that joint's axis in every configuration (the triangle
inequality along the chain: joint offsets, prismatic travel, geometry extents), so
a joint step dq moves no robot point more than ``sum_i R_i |dq_i|``
(collision_checker.py, edge_certificate.py).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.geometry import Box, Capsule, Convex, Cylinder, Ellipsoid, Mesh, Sphere
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointIndex

from w2s_drake.robot.panda import ARM_JOINTS, PandaModel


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


def CalcRobotGeometryBounds(
    *, plant: MultibodyPlant, inspector, panda: PandaModel, extra=()
) -> RobotGeometryBounds:
    """Bounds the robot's collision geometry for the edge step (module docstring).

    R_i sums, along the chain from arm joint i to each outboard body, the offsets
    of the joint frames from the body origins (plus the travel of prismatic joints),
    then adds the farthest extent of that body's collision geometry from its origin.
    ``extra``: model instances whose bodies are robot geometry too (a held object
    welded to the hand).
    """
    # For every body, the joints that have it as parent.
    children: dict[int, list] = {}
    for j in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(j))
        children.setdefault(int(joint.parent_body().index()), []).append(joint)
    radii = []
    extents: dict[int, float] = {}
    robot_bodies = [
        b
        for instance in (panda.instance, *extra)
        for b in plant.GetBodyIndices(instance)
    ]
    for b in robot_bodies:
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
    if isinstance(shape, (Convex, Mesh)):
        # A held object's convex pieces: Drake collides each as its hull.
        hull = shape.GetConvexHull()
        vertices = np.array([hull.vertex(i) for i in range(hull.num_vertices())])
        extent = vertices.max(axis=0) - vertices.min(axis=0)
        return float(np.linalg.norm(vertices, axis=1).max()), float(extent.min()) / 2
    raise ValueError(
        f"robot collision shape {type(shape).__name__} is not supported for the edge "
        "step bound; use spheres, capsules, cylinders, boxes or ellipsoids"
    )
