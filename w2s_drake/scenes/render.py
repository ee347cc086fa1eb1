"""Pictures of scenes: offscreen RGB renders (RenderEngineVtk) and Meshcat viewing.

The render camera is fixed relative to the payload (the target, or the container when
placing): it looks at it from 1 m away on the robot's side, at the payload's azimuth
about the base less 20 degrees, raised 55 degrees to look into open boxes and over
walls, or 30 degrees for shelves and cubbies (env types 5, 6) to look through their
opening. With the robot drawn, a wide camera looks at the whole workspace from the
robot's left shoulder instead (from the robot's side the arm would hide the payload).
"""

from __future__ import annotations

import dataclasses as dc
from pathlib import Path

import imageio.v3 as iio
import numpy as np
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    LightParameter,
    MakeRenderEngineVtk,
    MeshcatVisualizer,
    RenderCameraCore,
    RenderEngineVtkParams,
    StartMeshcat,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from w2s_drake.fileio import atomic_write
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.scenes.scene_models import AddScene

RENDERER = "scene_render_vtk"


@dc.dataclass
class RenderConfig:
    """The render camera and image."""

    width: int = 800
    height: int = 600
    # Vertical field of view, degrees.
    fov_y_deg: float = 45.0
    # Camera distance from the payload, m, and elevation, degrees.
    distance: float = 1.0
    # None: 30 degrees for shelves and cubbies, 55 otherwise.
    elevation_deg: float | None = None
    # Azimuth offset from the robot-to-payload direction, degrees (negative: from the
    # right of the robot's view).
    azimuth_offset_deg: float = -20.0
    # Draw the Panda at its home configuration.
    robot: bool = False


def look_at(p_WE: np.ndarray, p_WT: np.ndarray) -> RigidTransform:
    """X_WC of a camera at p_WE looking at p_WT (camera +z forward, +y down)."""
    forward = (p_WT - p_WE) / np.linalg.norm(p_WT - p_WE)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    return RigidTransform(RotationMatrix(np.column_stack([right, down, forward])), p_WE)


def camera_pose(scene: sp.SceneSpec, config: RenderConfig) -> RigidTransform:
    """The fixed render camera's pose X_WC for a scene (see the module docstring)."""
    payload = scene.container if scene.task == "place" else scene.target
    if config.robot or payload is None:  # The whole robot (or nothing to look at).
        return look_at(np.array([-0.75, 1.0, 1.2]), np.array([0.5, 0.0, 0.15]))
    p_WT = np.array(payload.X_WO.GetDeterministicValue().translation())
    azimuth = np.arctan2(p_WT[1], p_WT[0]) + np.deg2rad(config.azimuth_offset_deg)
    elevation_deg = config.elevation_deg
    if elevation_deg is None:
        elevation_deg = 30.0 if scene.env_type in (5, 6) else 55.0
    elevation = np.deg2rad(elevation_deg)
    # Behind the payload as seen from the robot: towards the base, then up.
    offset = -np.array(
        [np.cos(azimuth) * np.cos(elevation), np.sin(azimuth) * np.cos(elevation)]
        + [-np.sin(elevation)]
    )
    return look_at(p_WT + config.distance * offset, p_WT)


def _diagram(scene, decomposition, robot: bool):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=1e-3, discrete_contact_approximation="sap"),
        builder,
    )
    model = panda.AddPanda(plant=plant) if robot else None
    AddScene(scene=scene, plant=plant, decomposition=decomposition)
    plant.Finalize()
    if model is not None:
        joints = panda.arm_joint_indices(plant, model.instance)
        q = plant.GetDefaultPositions()
        q[joints] = panda.Q_HOME
        plant.SetDefaultPositions(q)
    return builder, plant, scene_graph


def render_engine_params() -> RenderEngineVtkParams:
    """The project's VTK look: a soft camera light plus a sun from above (VTK's shadow
    maps show acne on thin boards, so no shadows). Lights change colour images only,
    not depth or labels."""
    params = RenderEngineVtkParams()
    params.default_clear_color = [0.93, 0.94, 0.96]
    params.lights = [
        LightParameter(type="directional", frame="camera", intensity=0.55),
        LightParameter(
            type="directional", frame="world", direction=[0.3, 0.2, -1.0], intensity=0.7
        ),
    ]
    return params


def render_scene(
    scene: sp.SceneSpec,
    *,
    config: RenderConfig | None = None,
    decomposition: DecompositionConfig | None = None,
) -> np.ndarray:
    """An RGB image (height x width x 3, uint8) of the scene from the fixed camera."""
    config = config or RenderConfig()
    builder, plant, scene_graph = _diagram(scene, decomposition, config.robot)
    scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(render_engine_params()))
    info = CameraInfo(config.width, config.height, np.deg2rad(config.fov_y_deg))
    core = RenderCameraCore(RENDERER, info, ClippingRange(0.05, 10.0), RigidTransform())
    sensor = builder.AddSystem(
        RgbdSensor(
            parent_id=scene_graph.world_frame_id(),
            X_PB=camera_pose(scene, config),
            color_camera=ColorRenderCamera(core, False),
            depth_camera=DepthRenderCamera(core, DepthRange(0.06, 9.0)),
        )
    )
    builder.Connect(
        scene_graph.get_query_output_port(), sensor.query_object_input_port()
    )
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    image = sensor.color_image_output_port().Eval(sensor.GetMyContextFromRoot(context))
    return np.array(image.data[:, :, :3], dtype=np.uint8)


def save_render(
    scene: sp.SceneSpec,
    path: str | Path,
    *,
    config: RenderConfig | None = None,
    decomposition: DecompositionConfig | None = None,
) -> None:
    """Renders the scene and writes a PNG atomically."""
    rgb = render_scene(scene, config=config, decomposition=decomposition)
    atomic_write(Path(path), lambda tmp: iio.imwrite(tmp, rgb, extension=".png"))


def show_meshcat(
    scene: sp.SceneSpec,
    *,
    robot: bool = True,
    decomposition: DecompositionConfig | None = None,
):
    """Shows the scene (and the Panda at home) in Meshcat; returns the Meshcat.

    The caller keeps the process alive while the user looks (the CLI waits for Enter).
    """
    builder, plant, scene_graph = _diagram(scene, decomposition, robot)
    meshcat = StartMeshcat()
    MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.ForcedPublish(context)
    return meshcat
