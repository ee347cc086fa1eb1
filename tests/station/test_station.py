"""The station diagram: ports, joint tracking, gripper, perception, bad scenes."""

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from w2s_drake.perception.wrist_perception import PerceptionConfig
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.station.station import MakeStation, StationConfig


def _scene(p_target=(0.55, 0.0, 0.05), obstacles=()):
    target = sp.SceneObject(
        name="target",
        shape=sp.Box(size=[0.05, 0.05, 0.1]),
        X_WO=Transform(RigidTransform(list(p_target))),
        mass=0.1,
    )
    return sp.SceneSpec(env_type=0, target=target, obstacles=list(obstacles))


def _fixed_inputs(station, context, q, width):
    station.diagram.GetInputPort("panda_q_desired").FixValue(context, q)
    station.diagram.GetInputPort("panda_v_desired").FixValue(context, np.zeros(7))
    station.diagram.GetInputPort("gripper_width_desired").FixValue(context, [width])


def test_ports_have_frame_named_sizes():
    station = MakeStation(scene=_scene())
    d = station.diagram
    assert d.GetInputPort("panda_q_desired").size() == 7
    assert d.GetInputPort("panda_v_desired").size() == 7
    assert d.GetInputPort("gripper_width_desired").size() == 1
    assert d.GetOutputPort("panda_state").size() == 14
    assert d.GetOutputPort("gripper_width").size() == 1
    for name in ("wrist_depth_image", "wrist_label_image", "segmented_clouds"):
        d.GetOutputPort(name)


def test_arm_tracks_a_joint_command_and_gripper_closes_to_its_limit():
    station = MakeStation(scene=_scene(p_target=(0.55, 0.4, 0.05)))
    context = station.diagram.CreateDefaultContext()
    station.set_default_state(context)
    q_goal = panda.Q_HOME + np.array([0.3, 0.2, -0.2, 0.3, 0.2, -0.3, 0.4])
    _fixed_inputs(station, context, q_goal, 0.0)
    Simulator(station.diagram, context).AdvanceTo(1.5)
    state = station.diagram.GetOutputPort("panda_state").Eval(context)
    np.testing.assert_allclose(state[:7], q_goal, atol=5e-3)
    assert np.abs(state[7:]).max() < 1e-2
    width = station.diagram.GetOutputPort("gripper_width").Eval(context)[0]
    assert width < 1e-3


def test_wrist_camera_sees_the_target_and_clouds_are_seeded():
    scene = _scene(p_target=(0.5, 0.0, 0.05))
    station = MakeStation(scene=scene)
    context = station.diagram.CreateDefaultContext()
    station.set_default_state(context)
    port = station.diagram.GetOutputPort("segmented_clouds")
    clouds = port.Eval(context)
    assert clouds.target_W.raw_count > 30
    assert clouds.target_W.points.shape == (512, 3)
    # Seen target points lie on the box, in the world frame, but for noise and
    # segmentation errors at its silhouette (table pixels that bled into its label).
    p = clouds.target_W.points
    on_box = (np.abs(p[:, 0] - 0.5) < 0.032) & (np.abs(p[:, 1]) < 0.032)
    assert on_box.mean() > 0.8  # FPS favours the few silhouette outliers
    assert np.all(np.abs(p[:, :2] - [0.5, 0.0]) < 0.07)
    assert not clouds.table_W.empty
    perception_context = station.perception.GetMyMutableContextFromRoot(context)
    station.perception.set_seed(perception_context, 1)
    other = port.Eval(context)
    assert not np.array_equal(other.target_W.points, clouds.target_W.points)
    station.perception.set_seed(perception_context, 0)
    np.testing.assert_array_equal(port.Eval(context).target_W.points, p)


def test_noiseless_perception_puts_points_on_the_true_surfaces():
    station = MakeStation(
        scene=_scene(p_target=(0.5, 0.0, 0.05)),
        config=StationConfig(perception=PerceptionConfig.noiseless()),
    )
    context = station.diagram.CreateDefaultContext()
    station.set_default_state(context)
    clouds = station.diagram.GetOutputPort("segmented_clouds").Eval(context)
    table = clouds.table_W.points
    np.testing.assert_allclose(table[:, 2], 0.0, atol=2e-3)
    target = clouds.target_W.points
    # Box 0.05 x 0.05 x 0.1 at (0.5, 0, 0.05): points on its faces.
    d = np.abs(target - [0.5, 0.0, 0.05]) - [0.025, 0.025, 0.05]
    assert np.all(d.max(axis=1) < 2e-3) and np.all(d.max(axis=1) > -2e-3)


def test_a_camera_that_sees_no_target_flags_an_empty_cloud():
    # The target behind the robot, out of the wrist camera's view.
    station = MakeStation(scene=_scene(p_target=(-0.5, 0.0, 0.05)))
    context = station.diagram.CreateDefaultContext()
    station.set_default_state(context)
    clouds = station.diagram.GetOutputPort("segmented_clouds").Eval(context)
    assert clouds.target_W.empty and clouds.target_E.empty
    assert clouds.target_W.points.shape == (0, 3)
    assert not np.isnan(clouds.table_W.points).any()


def test_objects_inside_the_table_or_the_robot_are_rejected():
    with pytest.raises(sp.SceneSpecError, match="interpenetrate.*table"):
        MakeStation(scene=_scene(p_target=(0.55, 0.0, 0.0)))
    with pytest.raises(sp.SceneSpecError, match="interpenetrate.*panda"):
        MakeStation(scene=_scene(p_target=(0.0, 0.0, 0.2)))


def test_a_missing_mesh_is_named():
    scene = _scene()
    scene.obstacles.append(
        sp.SceneObject(
            name="ghost",
            shape=sp.Mesh(path="/nonexistent/ghost.obj"),
            X_WO=Transform(RigidTransform([0.5, 0.3, 0.05])),
        )
    )
    with pytest.raises(sp.SceneSpecError, match=r"obstacles\[0\].shape.path"):
        MakeStation(scene=scene)


def test_bad_station_config_is_rejected():
    with pytest.raises(ValueError, match="q0"):
        StationConfig(q0=[0.0] * 7)  # joint 4 at 0 is outside its range
    with pytest.raises(ValueError, match="gripper_force_limit"):
        StationConfig(gripper_force_limit=0.0)
