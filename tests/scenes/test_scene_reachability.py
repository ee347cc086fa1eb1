"""Collision-aware reachability and robot clearance."""

from __future__ import annotations

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.reachability import RobotScene

DOWN, FORWARD = np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0])


def _scene(lid: bool) -> sp.SceneSpec:
    scene = sp.SceneSpec()
    scene.target.shape = sp.Box(size=[0.04, 0.04, 0.1])
    scene.target.X_WO = Transform(RigidTransform([0.55, 0.0, 0.05]))
    if lid:  # a board 20 cm above the table over the target: no way in from above
        board = sp.SceneObject(
            name="lid", shape=sp.Box([0.3, 0.6, 0.02]), fixed=True, mass=1.0
        )
        board.X_WO = Transform(RigidTransform([0.6, 0.0, 0.21]))
        scene.structure.append(board)
    return scene


def _reach(robot: RobotScene, approach, cone_deg: float):
    return robot.reach(
        np.array([0.55, 0.0, 0.05]),
        approach_W=approach,
        cone=np.deg2rad(cone_deg),
        rng=np.random.default_rng(0),
        allow_touching="target",
    )


def test_open_target_is_reachable_from_above():
    robot = RobotScene(_scene(lid=False))
    result = _reach(robot, DOWN, 20)
    assert result.reachable and result.error <= np.sqrt(3) * 0.01 + 1e-6
    assert np.all(result.q >= panda.Q_LOWER - 1e-6)
    assert np.all(result.q <= panda.Q_UPPER + 1e-6)
    assert robot.robot_interpenetrations() == []


def test_a_board_above_blocks_the_top_but_not_the_side():
    robot = RobotScene(_scene(lid=True))
    assert not _reach(robot, DOWN, 20).reachable
    assert _reach(robot, FORWARD, 45).reachable


def test_robot_overlap_at_home_is_reported():
    scene = _scene(lid=False)
    # A block where the home pose's hand is (about 0.3 m in front, 0.5 m up).
    p_WH = [0.31, 0.0, 0.49]
    block = sp.SceneObject(name="block", shape=sp.Box([0.2, 0.2, 0.2]), fixed=True)
    block.X_WO = Transform(RigidTransform(p_WH))
    scene.structure.append(block)
    hits = RobotScene(scene).robot_interpenetrations()
    assert hits and all("block" in (a, b) for a, b, _ in hits)
    # Robot bodies are named instance/body, e.g. "panda::panda/panda_hand".
    assert any(name.endswith("/panda_hand") for a, b, _ in hits for name in (a, b))
