"""The shipped Panda model: kinematics against the DH chain, limits, collisions."""

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from w2s_drake.robot import panda


@pytest.fixture(scope="module")
def panda_plant():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 1e-3)
    model = panda.AddPanda(plant=plant)
    plant.Finalize()
    diagram = builder.Build()
    return diagram, plant, scene_graph, model


def _sample_q(rng, n):
    return rng.uniform(panda.Q_LOWER, panda.Q_UPPER, size=(n, 7))


def test_forward_kinematics_matches_dh_chain(panda_plant):
    diagram, plant, _, model = panda_plant
    context = plant.CreateDefaultContext()
    arm = panda.arm_joint_indices(plant, model.instance)
    rng = np.random.default_rng(0)
    for q in _sample_q(rng, 50):
        q_full = plant.GetPositions(context)
        q_full[arm] = q
        plant.SetPositions(context, q_full)
        expected = panda.dh_forward_kinematics(q)
        for i, X_0i in enumerate(expected, start=1):
            frame = plant.GetFrameByName(f"panda_link{i}", model.instance)
            X = frame.CalcPoseInWorld(context).GetAsMatrix4()
            assert np.abs(X[:3, 3] - X_0i[:3, 3]).max() < 1e-3  # 1 mm
            R_err = X[:3, :3].T @ X_0i[:3, :3]
            angle = np.arccos(np.clip((np.trace(R_err) - 1) / 2, -1, 1))
            assert angle < 1e-3  # 1 mrad


def test_dh_chain_reproduces_franka_flange_at_zero():
    # At q = 0 the flange is 0.088 m forward and 0.926 m up (Franka's docs).
    X_08 = panda.dh_forward_kinematics(np.zeros(7))[-1]
    np.testing.assert_allclose(X_08[:3, 3], [0.088, 0.0, 0.926], atol=1e-9)
    np.testing.assert_allclose(X_08[:3, 2], [0.0, 0.0, -1.0], atol=1e-9)


def test_dh_chain_rejects_wrong_length():
    with pytest.raises(ValueError, match="7 joint angles"):
        panda.dh_forward_kinematics(np.zeros(6))


def test_joint_limits_and_names_match_the_model(panda_plant):
    _, plant, _, model = panda_plant
    for i, name in enumerate(panda.ARM_JOINTS):
        joint = plant.GetJointByName(name, model.instance)
        assert joint.position_lower_limits()[0] == pytest.approx(panda.Q_LOWER[i])
        assert joint.position_upper_limits()[0] == pytest.approx(panda.Q_UPPER[i])
        assert joint.velocity_upper_limits()[0] == pytest.approx(panda.V_MAX[i])
    for name in panda.FINGER_JOINTS:
        joint = plant.GetJointByName(name, model.instance)
        assert joint.position_lower_limits()[0] == 0.0
        assert joint.position_upper_limits()[0] == pytest.approx(panda.FINGER_MAX)
    for name in panda.LINKS:
        plant.GetBodyByName(name, model.instance)
    for name in ("panda_tcp", "panda_wrist_camera"):
        plant.GetFrameByName(name, model.instance)


def _self_collisions(diagram, plant, scene_graph, model, q_arm, width=0.08):
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    q = plant.GetPositions(plant_context)
    q[panda.arm_joint_indices(plant, model.instance)] = q_arm
    for name in panda.FINGER_JOINTS:
        q[plant.GetJointByName(name, model.instance).position_start()] = width / 2
    plant.SetPositions(plant_context, q)
    query = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(context)
    )
    inspector = query.inspector()
    pairs = []
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(0.0):
        if pair.distance < 0:
            a = plant.GetBodyFromFrameId(inspector.GetFrameId(pair.id_A)).name()
            b = plant.GetBodyFromFrameId(inspector.GetFrameId(pair.id_B)).name()
            pairs.append(tuple(sorted((a, b))))
    return pairs


def test_no_self_collision_at_home_or_along_single_joint_sweeps(panda_plant):
    # Sweeping any one joint through its whole range from the ready pose is a motion
    # the real arm can make without touching itself.
    diagram, plant, scene_graph, model = panda_plant
    assert _self_collisions(diagram, plant, scene_graph, model, panda.Q_HOME) == []
    for j in range(7):
        if j in (1, 3):  # shoulder/elbow sweeps bring the hand into the base for real
            continue
        for value in np.linspace(panda.Q_LOWER[j], panda.Q_UPPER[j], 9):
            q = panda.Q_HOME.copy()
            q[j] = value
            assert _self_collisions(diagram, plant, scene_graph, model, q) == [], (j, q)


def test_folding_the_arm_onto_itself_is_a_self_collision(panda_plant):
    # The hand driven into the base column is a real self-collision; the filters
    # must not hide it.
    diagram, plant, scene_graph, model = panda_plant
    q = np.array([0.0, -1.76, 0.0, -3.07, 0.0, 0.5, 0.785])
    pairs = _self_collisions(diagram, plant, scene_graph, model, q)
    assert pairs, "expected the folded arm to touch itself"
