"""Collision-free placement with Drake distance queries, then a short physics settle.

PlacementWorld builds one Drake diagram holding the table, the structure (welded) and
every free object of a scene, parked far apart out of the way. Objects are then moved
one at a time to candidate poses; a pose is kept when the object clears everything
already placed by ``clearance`` (signed distance) and penetrates its support by at most
``support_tolerance``. A short simulation with SAP contact lets them come to rest.
"""

from __future__ import annotations

import dataclasses as dc
import functools

import numpy as np
import trimesh
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig, prepare_mesh_file
from w2s_drake.scenes.scene_models import AddScene

# Unplaced objects wait here, 1 m apart, far from the table.
_PARK = np.array([50.0, 0.0, 10.0])


class PlacementWorld:
    """A scene's objects in one diagram, for trying poses and settling.

    Args:
        scene: The scene; free objects may have any pose (they start parked).
        decomposition: coacd parameters and cache for Mesh shapes.
        time_step: The discrete plant's step for settling, s.
    """

    def __init__(
        self,
        scene: sp.SceneSpec,
        *,
        decomposition: DecompositionConfig | None = None,
        time_step: float = 4e-3,
    ):
        builder = DiagramBuilder()
        config = MultibodyPlantConfig(
            time_step=time_step, discrete_contact_approximation="sap"
        )
        self._plant, self._scene_graph = AddMultibodyPlant(config, builder)
        self.bodies = AddScene(
            scene=scene, plant=self._plant, decomposition=decomposition
        )
        self._plant.Finalize()
        self._diagram = builder.Build()
        self._context = self._diagram.CreateDefaultContext()
        self._plant_context = self._plant.GetMyContextFromRoot(self._context)
        # Geometry id -> object name, for reading distance query results.
        self._owner = {}
        for name, index in self.bodies.bodies.items():
            body = self._plant.get_body(index)
            for g in self._plant.GetCollisionGeometriesForBody(body):
                self._owner[g] = name
        self._free = [o.name for o in scene.all_objects() if not o.fixed]
        self.placed: set[str] = set()
        for i, name in enumerate(self._free):
            self._set_pose(name, RigidTransform(_PARK + [i, 0.0, 0.0]))

    def _set_pose(self, name: str, X_WO: RigidTransform) -> None:
        body = self._plant.get_body(self.bodies.bodies[name])
        self._plant.SetFreeBodyPose(self._plant_context, body, X_WO)

    def pose(self, name: str) -> RigidTransform:
        """The current pose of an object in the world."""
        body = self._plant.get_body(self.bodies.bodies[name])
        return self._plant.EvalBodyPoseInWorld(self._plant_context, body)

    def put(self, name: str, X_WO: RigidTransform) -> None:
        """Places ``name`` at X_WO unchecked, at rest (it may fall when simulated)."""
        self._set_pose(name, X_WO)
        self.placed.add(name)

    def try_pose(
        self,
        name: str,
        X_WO: RigidTransform,
        *,
        support: str,
        clearance: float,
        support_tolerance: float = 2e-3,
    ) -> bool:
        """Moves ``name`` to X_WO and keeps it there if it is collision-free.

        Args:
            name: A free object of the scene.
            X_WO: The candidate pose.
            support: The object it stands on ("table" or a structure part).
            clearance: Least distance to every other placed object or part, m.
            support_tolerance: Largest penetration into the support, m.

        Returns:
            True if kept; otherwise the object is parked again.
        """
        self._set_pose(name, X_WO)
        query = self._plant.get_geometry_query_input_port().Eval(self._plant_context)
        ok = True
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(clearance):
            a, b = self._owner.get(pair.id_A), self._owner.get(pair.id_B)
            if name not in (a, b):
                continue
            other = b if a == name else a
            if other in self._free and other not in self.placed:
                continue
            limit = -support_tolerance if other == support else clearance
            if pair.distance < limit:
                ok = False
                break
        if ok:
            self.placed.add(name)
        else:
            self._set_pose(name, RigidTransform(_PARK + [self._free.index(name), 0, 0]))
        return ok

    def settle(
        self, duration: float, *, max_duration: float = 1.2, speed: float = 0.005
    ) -> dict[str, RigidTransform]:
        """Simulates until everything rests; returns the placed objects' poses.

        Args:
            duration: Least simulated time, s.
            max_duration: Most simulated time, s.
            speed: Everything rests once no placed object moves faster, m/s.
        """
        for name in self._free:
            body = self._plant.get_body(self.bodies.bodies[name])
            self._plant.SetFreeBodySpatialVelocity(
                self._plant_context, body, _zero_velocity()
            )
        simulator = Simulator(self._diagram, self._context)
        start = self._context.get_time()
        simulator.AdvanceTo(start + duration)
        while (
            self._max_speed() > speed
            and self._context.get_time() < start + max_duration
        ):
            simulator.AdvanceTo(self._context.get_time() + 0.1)
        self._lift_out_of_contact()
        return {name: self.pose(name) for name in self.placed}

    def _max_speed(self) -> float:
        """The fastest translational speed of a placed object, m/s."""
        speeds = [0.0]
        for name in self.placed:
            body = self._plant.get_body(self.bodies.bodies[name])
            V = self._plant.EvalBodySpatialVelocityInWorld(self._plant_context, body)
            speeds.append(float(np.linalg.norm(V.translational())))
        return max(speeds)

    def _lift_out_of_contact(self, rounds: int = 3) -> None:
        """Raises resting objects by their (compliant) contact penetration.

        Settled objects sink a millimetre or two into their supports (contact is
        compliant); lifting the upper object of each penetrating pair leaves a scene
        without interpenetration, which the station checks before it starts.
        """
        for _ in range(rounds):
            query = self._plant.get_geometry_query_input_port().Eval(
                self._plant_context
            )
            lift: dict[str, float] = {}
            for pair in query.ComputePointPairPenetration():
                a, b = self._owner.get(pair.id_A), self._owner.get(pair.id_B)
                upper = self._upper(a, b)
                if upper is not None:
                    lift[upper] = max(lift.get(upper, 0.0), pair.depth + 2e-4)
            if not lift:
                return
            for name, dz in lift.items():
                X = self.pose(name)
                self._set_pose(
                    name, RigidTransform(X.rotation(), X.translation() + [0, 0, dz])
                )

    def _upper(self, a: str | None, b: str | None) -> str | None:
        """Of two objects in contact, the placed free one that is higher, if any."""
        free = [n for n in (a, b) if n in self.placed]
        if not free:
            return None
        return max(free, key=lambda n: self.pose(n).translation()[2])


def _zero_velocity() -> SpatialVelocity:
    return SpatialVelocity(np.zeros(3), np.zeros(3))


def collision_points(shape, decomposition: DecompositionConfig | None) -> np.ndarray:
    """Points of a shape's collision geometry in O whose hull is that geometry, m.

    Used to rest a rotated object on a support (its lowest point) and to keep its
    footprint inside a region. Spheres return an exact 6-point set (their extremes
    along the axes), which suffices for axis-aligned supports.
    """
    if isinstance(shape, sp.Box):
        corners = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
        return corners * np.asarray(shape.size) / 2
    if isinstance(shape, sp.Cylinder):
        a = np.linspace(0, 2 * np.pi, 48, endpoint=False)
        ring = np.stack([np.cos(a), np.sin(a)], axis=1) * shape.radius
        half = shape.length / 2
        return np.vstack([np.c_[ring, np.full(48, z)] for z in (-half, half)])
    if isinstance(shape, sp.Sphere):
        return np.vstack([np.eye(3), -np.eye(3)]) * shape.radius
    if isinstance(shape, sp.Mesh):
        return _mesh_points(shape.path, sp.mesh_scale(shape), decomposition)
    raise sp.SceneSpecError(f"shape: unknown type {type(shape).__name__}")


def _mesh_points(path, scale, decomposition) -> np.ndarray:
    scale = float(scale) if np.ndim(scale) == 0 else tuple(map(float, scale))
    return _mesh_points_cached(str(path), scale, decomposition or DecompositionConfig())


@functools.lru_cache(maxsize=512)
def _mesh_points_cached(path: str, scale, config: DecompositionConfig):
    prepared = prepare_mesh_file(path, scale=scale, config=config)
    points = [trimesh.load(p, force="mesh").vertices for p in prepared.piece_paths]
    return np.vstack(points)


def rest_pose(
    points_O: np.ndarray, R_WO: RotationMatrix, p_xy, support_z: float
) -> RigidTransform:
    """X_WO with rotation R_WO, O over p_xy, lowest point on z = support_z (+0.5 mm)."""
    z_min = float((points_O @ R_WO.matrix().T)[:, 2].min())
    return RigidTransform(R_WO, [p_xy[0], p_xy[1], support_z - z_min + 5e-4])


class UnstableRestError(RuntimeError):
    """An object dropped on the table did not come to rest where it was put."""


def settled_on_table(
    obj: sp.SceneObject,
    *,
    decomposition: DecompositionConfig | None = None,
    max_duration: float = 3.0,
    max_roll: float = 0.05,
) -> RigidTransform:
    """Where ``obj`` (alone, free, at ``obj.X_WO`` on the table) comes to rest.

    An object put down in an unstable pose (an egg on its tip) falls over; an episode
    must not start with it still falling, so open scenes rest their objects first.
    Raises UnstableRestError if it still moves after ``max_duration`` s or rolled
    more than ``max_roll`` m from where it was put.
    """
    X_WO = obj.X_WO.GetDeterministicValue()
    scene = sp.SceneSpec(target=dc.replace(obj, name="target", fixed=False))
    # The station's step: contact jitter at a coarser step reads as motion.
    world = PlacementWorld(scene, decomposition=decomposition, time_step=2e-3)
    world.put("target", X_WO)
    simulator = Simulator(world._diagram, world._context)
    window = 0.2
    X_prev = X_WO
    while True:
        simulator.AdvanceTo(world._context.get_time() + window)
        X_now = world.pose("target")
        # Still: over the last window it moved < 1 mm and tilted < 1 degree
        # (velocities jitter in resting contact, displacements do not). A slow spin
        # about the vertical is ignored: point contact on a flat face is one point,
        # about which a resting box can creep.
        moved = np.linalg.norm(X_now.translation() - X_prev.translation())
        # The world's vertical in the object's frame: unchanged by a spin about it.
        z_prev = X_prev.rotation().row(2)
        z_now = X_now.rotation().row(2)
        tilted = np.arccos(np.clip(z_prev @ z_now, -1.0, 1.0))
        if moved < 1e-3 and tilted < np.deg2rad(1.0):
            break
        if world._context.get_time() >= max_duration:
            raise UnstableRestError(f"{obj.name} still moves after {max_duration} s")
        X_prev = X_now
    world._lift_out_of_contact()
    X_rest = world.pose("target")
    rolled = np.linalg.norm((X_rest.translation() - X_WO.translation())[:2])
    if rolled > max_roll:
        raise UnstableRestError(f"{obj.name} rolled {rolled * 100:.1f} cm")
    return X_rest


def footprint_radius(points_O: np.ndarray, R_WO: RotationMatrix) -> float:
    """Horizontal radius of the rotated points about O, m."""
    return float(np.linalg.norm((points_O @ R_WO.matrix().T)[:, :2], axis=1).max())
