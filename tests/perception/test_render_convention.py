"""Back-projected renders land on the true surfaces (pixel-centre convention)."""

import numpy as np
import pytest
from pydrake.geometry import (
    Box,
    MakeRenderEngineVtk,
    RenderEngineVtkParams,
    SceneGraph,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraConfig, RgbdSensor

from w2s_drake.perception.point_cloud import CameraIntrinsics, transform_points


@pytest.mark.parametrize("p_xy", [(0.0, 0.0), (0.013, -0.021)])
def test_box_top_seen_from_above_is_where_it_is(p_xy):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    plant.RegisterVisualGeometry(
        plant.world_body(), RigidTransform(), Box(0.1, 0.1, 0.1), "box", [1, 0, 0, 1]
    )
    plant.Finalize()
    scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams()))
    config = CameraConfig(
        width=160, height=120, focal=CameraConfig.FovDegrees(y=58), renderer_name="vtk"
    )
    _, depth_camera = config.MakeCameras()
    X_WC = RigidTransform(RotationMatrix.MakeXRotation(np.pi), [*p_xy, 1.05])
    sensor = builder.AddSystem(
        RgbdSensor(SceneGraph.world_frame_id(), X_WC, depth_camera=depth_camera)
    )
    builder.Connect(
        scene_graph.get_query_output_port(), sensor.query_object_input_port()
    )
    diagram = builder.Build()
    context = sensor.GetMyContextFromRoot(diagram.CreateDefaultContext())
    depth = sensor.depth_image_32F_output_port().Eval(context).data[:, :, 0]
    intrinsics = CameraIntrinsics.from_camera_info(depth_camera.core().intrinsics())
    top = np.abs(depth - 1.0) < 1e-3
    p_W = transform_points(X_WC, intrinsics.rays_C()[top] * depth[top][:, None])
    # Every back-projected point of the top face lies on it, and it is covered to
    # within a pixel (9.2 mm at 1 m) of every edge.
    assert np.abs(p_W[:, :2]).max() <= 0.0501
    pixel = 1.0 / intrinsics.fx
    assert np.all(p_W[:, :2].min(axis=0) < -0.05 + pixel)
    assert np.all(p_W[:, :2].max(axis=0) > 0.05 - pixel)
