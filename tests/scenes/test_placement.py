"""settled_on_table: objects put down in an unstable pose fall before an episode."""

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RollPitchYaw

from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.placement import (
    UnstableRestError,
    collision_points,
    rest_pose,
    settled_on_table,
)


def _box_on_table(rpy, xy=(0.5, 0.0)):
    shape = sp.Box(size=[0.04, 0.04, 0.12])
    R = RollPitchYaw(rpy).ToRotationMatrix()
    X_WO = rest_pose(collision_points(shape, None), R, xy, 0.0)
    return sp.SceneObject(name="box", shape=shape, X_WO=Transform(X_WO), mass=0.1)


def test_a_stable_object_stays_where_it_was_put():
    obj = _box_on_table([0.0, 0.0, 0.3])
    X_before = obj.X_WO.GetDeterministicValue()
    X_rest = settled_on_table(obj)
    assert np.linalg.norm(X_rest.translation() - X_before.translation()) < 2e-3
    angle = (X_before.rotation().inverse() @ X_rest.rotation()).ToAngleAxis().angle()
    assert angle < np.deg2rad(1.0)


def test_a_tall_box_on_its_edge_falls_onto_a_face_and_rests():
    # Tilted 30 degrees onto one bottom edge: its centre of mass is outside the
    # edge's support, so it tips over.
    obj = _box_on_table([np.deg2rad(30), 0.0, 0.0])
    X_rest = settled_on_table(obj, max_roll=0.2)
    # Lying on a long face: the centre is 2 cm above the table, the long axis flat.
    assert X_rest.translation()[2] == pytest.approx(0.02, abs=3e-3)
    assert abs(X_rest.rotation().col(2)[2]) < 0.05


def test_an_object_that_moves_far_is_rejected():
    obj = _box_on_table([np.deg2rad(30), 0.0, 0.0])
    with pytest.raises(UnstableRestError, match="rolled"):
        settled_on_table(obj, max_roll=0.01)


def test_settling_leaves_the_object_out_of_the_table():
    obj = _box_on_table([0.0, 0.0, 0.0])
    X_rest = settled_on_table(obj)
    lowest = (collision_points(obj.shape, None) @ X_rest.rotation().matrix().T)[
        :, 2
    ].min() + X_rest.translation()[2]
    assert -1e-4 <= lowest < 2e-3


def test_scene_objects_are_rigid_hydroelastic_and_finger_pads_soft():
    from pydrake.geometry import Role

    from w2s_drake.station.station import MakeRobotDiagram

    scene = sp.SceneSpec(
        target=sp.SceneObject(
            name="can",
            shape=sp.Cylinder(radius=0.03, length=0.1),
            X_WO=Transform(RigidTransform([0.5, 0.0, 0.05])),
        )
    )
    robot, _ = MakeRobotDiagram(scene=scene)
    plant, inspector = robot.plant(), robot.scene_graph().model_inspector()

    def hydroelastic(body_name):
        g = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(body_name))[0]
        props = inspector.GetProperties(g, Role.kProximity)
        # Only compliant geometry has a modulus; both kinds have a compliance type.
        return (
            props.HasProperty("hydroelastic", "compliance_type"),
            props.HasProperty("hydroelastic", "hydroelastic_modulus"),
        )

    assert hydroelastic("panda_leftfinger") == (True, True)
    assert hydroelastic("panda_rightfinger") == (True, True)
    assert hydroelastic("can") == (True, False)
    assert hydroelastic("panda_hand") == (False, False)
