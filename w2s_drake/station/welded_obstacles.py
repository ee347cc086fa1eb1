"""Obstacles welded at rest: a cheaper plant for skill episodes (opt-in,
``StationConfig.weld_obstacles``; docs/affordance.md, "Rollout speed").

A skill episode ends at the robot's first contact with anything but the target
(DESIGN §5), so an obstacle moves only when the target pushes it or while it settles
on its support. Welding the obstacles removes their 6 DOF each and their contacts
with the table, the structure and each other (Drake filters contact between bodies
welded to the world) from every SAP step. The target and the container stay free:
the grasped or held object and the place's goal are the physics the verdict reads.

Where: a scene's poses are the generator's settled ones lifted out of contact
(scenes/placement.py), and in the station a box-like object then sinks 3-9 mm into
the table during the first second (docs/scenes.md, "Known limitations"). So the
obstacles are welded where the station's own physics puts them after
``SETTLE_S``: one simulation of the scene without the robot and the target (placed
clear of the obstacles, or held in the hand when placing, where the scene's pose of
it may be in the air), everything else free, with the station's plant config, once
per built station.
"""

import dataclasses as dc

from pydrake.common.schema import Transform
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.scenes.scene_models import AddScene

# Simulated seconds of the settle: the sinking of docs/scenes.md is over by then.
SETTLE_S = 1.0


def obstacle_rest_poses(
    scene: sp.SceneSpec,
    plant_config: MultibodyPlantConfig,
    *,
    decomposition: DecompositionConfig | None = None,
    settle_s: float = SETTLE_S,
) -> dict:
    """The free obstacles' poses (by name, RigidTransform X_WO) after ``settle_s``
    of the scene without its target under ``plant_config``, the other objects free
    as in an episode."""
    if not settle_s >= 0:
        raise ValueError(f"settle_s {settle_s}: must be >= 0 s")
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(plant_config, builder)
    # The "grasp" task: a place scene without its held object does not validate.
    settled = dc.replace(scene, task="grasp", target=None)
    bodies = AddScene(scene=settled, plant=plant, decomposition=decomposition)
    plant.Finalize()
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(settle_s)
    plant_context = plant.GetMyContextFromRoot(simulator.get_context())
    return {
        obj.name: plant.EvalBodyPoseInWorld(
            plant_context, plant.get_body(bodies.bodies[obj.name])
        )
        for obj in scene.obstacles
        if not obj.fixed
    }


def with_obstacles_welded(
    scene: sp.SceneSpec,
    plant_config: MultibodyPlantConfig,
    *,
    decomposition: DecompositionConfig | None = None,
    settle_s: float = SETTLE_S,
) -> sp.SceneSpec:
    """A copy of ``scene`` whose free obstacles are fixed at their rest poses
    (obstacle_rest_poses); the target, the container and the structure as given."""
    poses = obstacle_rest_poses(
        scene, plant_config, decomposition=decomposition, settle_s=settle_s
    )
    return dc.replace(
        scene,
        obstacles=[
            obj
            if obj.fixed
            else dc.replace(obj, fixed=True, X_WO=Transform(poses[obj.name]))
            for obj in scene.obstacles
        ],
    )
