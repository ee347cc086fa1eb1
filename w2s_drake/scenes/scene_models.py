"""AddScene: a SceneSpec's table and objects as Drake bodies; interpenetration checks.

Each object becomes its own model instance named after ``SceneObject.name`` holding one
body of the same name: a free body (default pose X_WO) unless ``fixed``, when it is
welded to the world. Primitive shapes map to Drake Box / Cylinder / Sphere; a Mesh shape
is drawn with its repaired OBJ and collides as its convex pieces (decomposition.py).

Perception labels: MultibodyPlant gives every visual geometry the render label
``RenderLabel(int(body.index()))`` unless told otherwise (Drake 1.51; checked by
tests/scenes/test_scene_models.py with a label render). ``SceneBodies.label_roles()``
turns those labels into roles.
"""

from __future__ import annotations

import dataclasses as dc
import functools
from typing import NamedTuple

import numpy as np
import trimesh
from pydrake.geometry import (
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    Convex,
    Cylinder,
    Mesh,
    ProximityProperties,
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import (
    BodyIndex,
    CalcSpatialInertia,
    ModelInstanceIndex,
)
from pydrake.systems.framework import Context

from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig, prepare_mesh_shape

ROLES = ("table", "target", "obstacle", "structure", "container")
# Coulomb friction (static = dynamic) of the target / held object, and of the rest.
TARGET_FRICTION = 0.9
DEFAULT_FRICTION = 0.6


@dc.dataclass(frozen=True)
class SceneBodies:
    """What AddScene added: model instances and bodies by name, and their roles."""

    # Model instance of each object (and "table"), by object name.
    instances: dict[str, ModelInstanceIndex]
    # The one body of each object, by object name.
    bodies: dict[str, BodyIndex]
    # The target (grasp) or held object (place); None in a planning-only scene.
    target: BodyIndex | None
    # Role in ROLES of every body AddScene added.
    roles: dict[BodyIndex, str]

    def role_of(self, body: BodyIndex) -> str | None:
        """The role of a body, or None for bodies AddScene did not add (the robot)."""
        return self.roles.get(body)

    def label_roles(self) -> dict[int, str]:
        """Render label value -> role, for turning label images into segmented clouds.

        Uses Drake's default perception label, RenderLabel(int(body_index)).
        """
        return {int(body): role for body, role in self.roles.items()}

    def name_of(self, body: BodyIndex) -> str:
        """The object name of one of the scene's bodies."""
        for name, index in self.bodies.items():
            if index == body:
                return name
        raise KeyError(f"body {body} was not added by AddScene")


def AddScene(
    *,
    scene: sp.SceneSpec,
    plant: MultibodyPlant,
    decomposition: DecompositionConfig | None = None,
    weld_all: bool = False,
) -> SceneBodies:
    """Adds the table and every object of ``scene`` to ``plant`` (before Finalize).

    Args:
        scene: The scene; validated first.
        plant: A plant registered with a SceneGraph, not yet finalised.
        decomposition: coacd parameters and cache for Mesh shapes.
        weld_all: Weld free objects too, at X_WO (for collision checking and planning
            plants in which nothing but the robot moves).

    Raises:
        SceneSpecError: the scene is invalid (naming the field), e.g. a missing mesh.
        MeshError: a mesh is not watertight or is degenerate.
        DecompositionError: coacd crashed or timed out on a mesh.
    """
    scene.validate()
    instances: dict[str, ModelInstanceIndex] = {}
    bodies: dict[str, BodyIndex] = {}
    roles: dict[BodyIndex, str] = {}

    # The table: a welded box whose top face is the world xy-plane (if any).
    if scene.table is not None:
        table = sp.SceneObject(
            name="table",
            shape=sp.Box(size=list(scene.table.size)),
            fixed=True,
            mass=10.0,
            rgba=[0.85, 0.78, 0.66, 1.0],
        )
        cx, cy = scene.table.center_xy
        X_WTable = RigidTransform([cx, cy, -scene.table.size[2] / 2])
        table_body = _add_object(plant, table, X_WTable, "table", decomposition)
        instances["table"], bodies["table"] = (
            table_body.model_instance(),
            table_body.index(),
        )
        roles[table_body.index()] = "table"

    for field, obj, role in _objects_with_roles(scene):
        X_WO = obj.X_WO.GetDeterministicValue()
        welded = obj if not weld_all or obj.fixed else dc.replace(obj, fixed=True)
        body = _add_object(plant, welded, X_WO, field, decomposition)
        instances[obj.name], bodies[obj.name] = body.model_instance(), body.index()
        roles[body.index()] = role
    return SceneBodies(
        instances=instances,
        bodies=bodies,
        target=None if scene.target is None else bodies[scene.target.name],
        roles=roles,
    )


def _objects_with_roles(scene: sp.SceneSpec):
    if scene.target is not None:
        yield "target", scene.target, "target"
    for i, obj in enumerate(scene.obstacles):
        yield f"obstacles[{i}]", obj, "obstacle"
    for i, obj in enumerate(scene.structure):
        yield f"structure[{i}]", obj, "structure"
    if scene.container is not None:
        yield "container", scene.container, "container"


def _add_object(plant, obj: sp.SceneObject, X_WO, field, decomposition):
    """Adds one object as its own model instance; returns its body."""
    instance = plant.AddModelInstance(obj.name)
    visuals, collisions, M_OOo_O = _drake_geometry(obj, field, decomposition)
    body = plant.AddRigidBody(obj.name, instance, M_OOo_O)
    friction = TARGET_FRICTION if field == "target" else DEFAULT_FRICTION
    proximity = ProximityProperties()
    AddContactMaterial(
        friction=CoulombFriction(friction, friction), properties=proximity
    )
    # Rigid hydroelastic, for the soft finger pads (models/panda); every other pair
    # has no compliant side and falls back to point contact.
    rigid = ProximityProperties(proximity)
    # The hint sets the rigid mesh of a primitive cylinder or sphere (5 mm edges);
    # convex pieces and boxes use their own surfaces.
    AddRigidHydroelasticProperties(resolution_hint=5e-3, properties=rigid)
    for i, shape in enumerate(visuals):
        plant.RegisterVisualGeometry(
            body,
            RigidTransform(),
            shape,
            f"{obj.name}_visual_{i}",
            np.asarray(obj.rgba),
        )
    for i, shape in enumerate(collisions):
        properties = rigid if _hydroelastic_ok(shape) else proximity
        plant.RegisterCollisionGeometry(
            body, RigidTransform(), shape, f"{obj.name}_collision_{i}", properties
        )
    if obj.fixed:
        plant.WeldFrames(plant.world_frame(), body.body_frame(), X_WO)
    else:
        plant.SetDefaultFloatingBaseBodyPose(body, X_WO)
    return body


def _hydroelastic_ok(shape) -> bool:
    """False for a flat or needle-thin convex piece, whose hydroelastic mesh Drake
    cannot build (coacd occasionally emits one); such a piece stays point contact."""
    if not isinstance(shape, Convex):
        return True
    return _piece_is_solid(str(shape.source().path()))


@functools.lru_cache(maxsize=4096)
def _piece_is_solid(path: str) -> bool:
    hull = trimesh.load(path, force="mesh").convex_hull
    return bool(hull.volume > 1e-9 and min(hull.extents) > 1e-4)


def _drake_geometry(obj: sp.SceneObject, field: str, decomposition):
    """Visual shapes, collision shapes and spatial inertia (about Oo, in O) of obj."""
    shape = obj.shape
    # A welded object's mass is never used (the spec allows 0): any positive one.
    mass = obj.mass if not obj.fixed else 1.0
    if isinstance(shape, sp.Box):
        drake_shape = Box(*shape.size)
    elif isinstance(shape, sp.Cylinder):
        drake_shape = Cylinder(shape.radius, shape.length)
    elif isinstance(shape, sp.Sphere):
        drake_shape = Sphere(shape.radius)
    elif isinstance(shape, sp.Mesh):
        prepared = prepare_mesh_shape(
            shape, config=decomposition, field=f"{field}.shape.path"
        )
        visual = Mesh(str(prepared.visual_path))
        M = CalcSpatialInertia(visual, mass / prepared.volume)
        pieces = [Convex(str(p)) for p in prepared.piece_paths]
        return [visual], pieces, M
    else:
        raise sp.SceneSpecError(
            f"{field}.shape: unknown shape type {type(shape).__name__}"
        )
    M = CalcSpatialInertia(drake_shape, mass / _primitive_volume(shape))
    return [drake_shape], [drake_shape], M


def _primitive_volume(shape) -> float:
    if isinstance(shape, sp.Box):
        return float(np.prod(shape.size))
    if isinstance(shape, sp.Cylinder):
        return float(np.pi * shape.radius**2 * shape.length)
    return float(4.0 / 3.0 * np.pi * shape.radius**3)


class Interpenetration(NamedTuple):
    """Two bodies that overlap by ``depth`` metres."""

    name_a: str
    name_b: str
    depth: float


def find_interpenetrations(
    plant: MultibodyPlant, plant_context: Context, *, tolerance: float = 1e-3
) -> list[Interpenetration]:
    """Pairs of bodies whose collision geometries overlap by more than ``tolerance``.

    Works on any finalised plant connected to a SceneGraph (the scene from AddScene, the
    robot, anything else), in the configuration of ``plant_context``. Pairs the plant
    filters (bodies welded together, e.g. the table and structures; adjacent robot
    links) are not reported. Bodies alone in their model instance are named after it
    (scene objects: their object name); others as ``instance/body``.

    Args:
        plant: The plant.
        plant_context: Its context (a subcontext of the diagram context).
        tolerance: Overlaps up to this depth (m) are contact, not interpenetration.

    Returns:
        One entry per body pair, deepest overlap first.
    """
    query = plant.get_geometry_query_input_port().Eval(plant_context)
    inspector = query.inspector()
    deepest: dict[tuple[str, str], float] = {}
    for pair in query.ComputePointPairPenetration():
        if pair.depth <= tolerance:
            continue
        names = []
        for geometry in (pair.id_A, pair.id_B):
            body = plant.GetBodyFromFrameId(inspector.GetFrameId(geometry))
            names.append(_body_name(plant, body))
        key = tuple(sorted(names))
        deepest[key] = max(deepest.get(key, 0.0), pair.depth)
    found = [Interpenetration(a, b, d) for (a, b), d in deepest.items()]
    return sorted(found, key=lambda x: -x.depth)


def check_no_interpenetration(
    plant: MultibodyPlant, plant_context: Context, *, tolerance: float = 1e-3
) -> None:
    """Raises SceneSpecError listing interpenetrating bodies, if any (see above)."""
    found = find_interpenetrations(plant, plant_context, tolerance=tolerance)
    if found:
        listed = ", ".join(f"{a} and {b} by {1000 * d:.1f} mm" for a, b, d in found)
        raise sp.SceneSpecError(f"objects interpenetrate: {listed}")


def _body_name(plant: MultibodyPlant, body) -> str:
    instance = body.model_instance()
    name = plant.GetModelInstanceName(instance)
    if len(plant.GetBodyIndices(instance)) == 1 and body.name() == name:
        return name
    return f"{name}/{body.name()}"
