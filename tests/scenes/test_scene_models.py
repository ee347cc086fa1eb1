"""AddScene: bodies, roles, perception labels, mesh objects and interpenetration."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineVtkParams,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo

from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.scene_models import (
    AddScene,
    check_no_interpenetration,
    find_interpenetrations,
)


def _at(x, y, z) -> Transform:
    return Transform(RigidTransform([x, y, z]))


def _scene() -> sp.SceneSpec:
    scene = sp.SceneSpec()
    scene.target.shape = sp.Box(size=[0.05, 0.05, 0.1])
    scene.target.X_WO = _at(0.55, 0.0, 0.05)
    scene.obstacles = [
        sp.SceneObject(
            name="can", shape=sp.Cylinder(0.03, 0.1), X_WO=_at(0.55, 0.2, 0.05)
        ),
        sp.SceneObject(name="ball", shape=sp.Sphere(0.03), X_WO=_at(0.45, -0.2, 0.03)),
    ]
    scene.structure = [
        sp.SceneObject(
            name="wall",
            shape=sp.Box([0.02, 0.4, 0.3]),
            X_WO=_at(0.7, 0, 0.15),
            fixed=True,
        )
    ]
    return scene


def _build(scene, decomposition=None, renderer=False):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 1e-3)
    bodies = AddScene(scene=scene, plant=plant, decomposition=decomposition)
    plant.Finalize()
    if renderer:
        scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams()))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    return plant, scene_graph, bodies, diagram, context


def test_bodies_roles_and_poses():
    plant, _, bodies, _, context = _build(_scene())
    plant_context = plant.GetMyContextFromRoot(context)
    assert set(bodies.instances) == {"table", "target", "can", "ball", "wall"}
    assert bodies.role_of(bodies.bodies["wall"]) == "structure"
    assert bodies.role_of(bodies.bodies["can"]) == "obstacle"
    assert bodies.role_of(bodies.target) == "target"
    assert bodies.name_of(bodies.target) == "target"
    # Free bodies start at X_WO; the wall and the table are welded.
    target = plant.get_body(bodies.target)
    assert target.is_floating_base_body()
    assert not plant.get_body(bodies.bodies["wall"]).is_floating_base_body()
    X_WT = plant.EvalBodyPoseInWorld(plant_context, target)
    np.testing.assert_allclose(X_WT.translation(), [0.55, 0.0, 0.05])
    assert target.default_mass() == pytest.approx(0.1)
    # Nothing overlaps: objects only touch the table top.
    assert find_interpenetrations(plant, plant_context) == []
    check_no_interpenetration(plant, plant_context)


def test_interpenetration_is_reported_with_names_and_depth():
    scene = _scene()
    scene.obstacles[1].X_WO = _at(0.45, -0.2, 0.01)  # 2 cm into the table
    scene.obstacles[0].X_WO = _at(0.55, 0.05, 0.05)  # 1 cm into the target (x-y)
    plant, _, _, _, context = _build(scene)
    found = find_interpenetrations(plant, plant.GetMyContextFromRoot(context))
    pairs = {(a, b): d for a, b, d in found}
    assert pairs.keys() == {("ball", "table"), ("can", "target")}
    assert pairs[("ball", "table")] == pytest.approx(0.02, abs=1e-6)
    assert pairs[("can", "target")] == pytest.approx(0.005, abs=1e-6)
    with pytest.raises(sp.SceneSpecError, match="ball and table by 20.0 mm"):
        check_no_interpenetration(plant, plant.GetMyContextFromRoot(context))


def test_default_render_label_is_the_body_index():
    """Drake labels each visual geometry RenderLabel(int(body_index)) by default."""
    plant, scene_graph, bodies, _, context = _build(_scene(), renderer=True)
    core = RenderCameraCore(
        "vtk", CameraInfo(64, 48, np.pi / 3), ClippingRange(0.05, 5.0), RigidTransform()
    )
    # Camera 0.6 m above the target looking straight down (camera +z forward).
    X_WC = RigidTransform(RollPitchYaw(np.pi, 0, 0), [0.55, 0.0, 0.6])
    query = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(context)
    )
    image = query.RenderLabelImage(
        ColorRenderCamera(core, False), scene_graph.world_frame_id(), X_WC
    )
    labels = np.asarray(image.data)[..., 0]
    roles = bodies.label_roles()
    assert roles[int(labels[24, 32])] == "target"  # centre pixel
    seen = {roles.get(int(v)) for v in np.unique(labels)}
    assert {"target", "table"} <= seen


def test_mesh_object_collides_as_convex_pieces(cup_obj, decomposition):
    scene = _scene()
    scene.obstacles.append(
        sp.SceneObject(
            name="cup", shape=sp.Mesh(path=cup_obj), X_WO=_at(0.4, 0.2, 0.04)
        )
    )
    plant, scene_graph, bodies, _, context = _build(scene, decomposition)
    inspector = scene_graph.model_inspector()
    cup = plant.get_body(bodies.bodies["cup"])
    collision = plant.GetCollisionGeometriesForBody(cup)
    assert len(collision) > 1  # non-convex: several pieces
    assert all(inspector.GetShape(g).__class__.__name__ == "Convex" for g in collision)
    # Mass from the spec; the centre of mass lies on the cup's axis, below its middle
    # (the bottom is solid, the top open).
    M = cup.default_spatial_inertia()
    assert M.get_mass() == pytest.approx(0.1)
    p_com = M.get_com()
    assert abs(p_com[0]) < 1e-3 and abs(p_com[1]) < 1e-3 and p_com[2] < -1e-3
    plant_context = plant.GetMyContextFromRoot(context)
    assert find_interpenetrations(plant, plant_context) == []
    # A ball inside the cup's cavity does not touch its (decomposed) walls.
    scene.obstacles[1].X_WO = _at(0.4, 0.2, 0.045)
    scene.obstacles[1].shape = sp.Sphere(0.015)
    plant, _, _, _, context = _build(scene, decomposition)
    assert find_interpenetrations(plant, plant.GetMyContextFromRoot(context)) == []


def test_missing_mesh_names_the_field(tmp_path):
    scene = _scene()
    scene.obstacles[0].shape = sp.Mesh(path=str(tmp_path / "nope.obj"))
    with pytest.raises(sp.SceneSpecError, match=r"obstacles\[0\].shape.path"):
        _build(scene)
