"""Independent geometric checks for tests: Drake's own signed distances, outside the
code under test."""

import numpy as np

from w2s_drake.planning.collision_checker import MakePlanningDiagram
from w2s_drake.scenes import spec as sp
from w2s_drake.station.station import SetPandaPositions


def robot_env_distance(scene: sp.SceneSpec, q: np.ndarray) -> float:
    """The smallest signed distance between a Panda geometry and anything else (m),
    from SceneGraph's query object, fingers open."""
    diagram, model = MakePlanningDiagram(scene=scene)
    plant, scene_graph = diagram.plant(), diagram.scene_graph()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    SetPandaPositions(
        plant=plant, plant_context=plant_context, model=model, q=q, gripper_width=0.08
    )
    query = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(context)
    )
    inspector = query.inspector()
    best = np.inf
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance=0.2):
        owners = [
            plant.GetBodyFromFrameId(inspector.GetFrameId(i)).model_instance()
            == model.instance
            for i in (pair.id_A, pair.id_B)
        ]
        if sum(owners) == 1:
            best = min(best, pair.distance)
    return best


def held_env_distance(scene: sp.SceneSpec, q: np.ndarray, attached) -> float:
    """The smallest signed distance between the robot, holding ``attached`` (a
    planning.HandAttachment) in its hand, and the rest of the scene (m), from
    SceneGraph's query object: the held object counts as the robot's."""
    diagram, model = MakePlanningDiagram(scene=scene, attached=attached)
    plant, scene_graph = diagram.plant(), diagram.scene_graph()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    SetPandaPositions(
        plant=plant,
        plant_context=plant_context,
        model=model,
        q=q,
        gripper_width=attached.width,
    )
    query = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(context)
    )
    inspector = query.inspector()
    held = plant.GetBodyByName(attached.name).model_instance()
    best = np.inf
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance=0.2):
        owners = [
            plant.GetBodyFromFrameId(inspector.GetFrameId(i)).model_instance()
            in (model.instance, held)
            for i in (pair.id_A, pair.id_B)
        ]
        if sum(owners) == 1:
            best = min(best, pair.distance)
    return best
