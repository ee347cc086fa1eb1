"""Shared scenes and checkers for the planning tests."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.common.schema import Transform

from w2s_drake.planning.planner import MakePandaCollisionChecker
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.scenes.spec import Box, SceneObject, SceneSpec


def _wall_scene(thickness: float = 0.02, height: float = 0.6) -> SceneSpec:
    """A fixed panel in the xz-plane in front of the robot, a target beside it."""
    scene = SceneSpec()
    scene.target.shape = Box(size=[0.04, 0.04, 0.1])
    scene.target.X_WO = Transform(translation=[0.6, 0.3, 0.05])
    scene.structure.append(
        SceneObject(
            name="wall",
            shape=Box(size=[0.4, thickness, height]),
            X_WO=Transform(translation=[0.6, 0.0, height / 2]),
            fixed=True,
        )
    )
    return scene


@pytest.fixture
def wall_scene():
    """wall_scene(thickness=0.02, height=0.6) -> SceneSpec."""
    return _wall_scene


@pytest.fixture
def q_left():
    """The hand low over the table left of the wall (y = +0.29 m)."""
    return np.array([0.5, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8])


@pytest.fixture
def q_right():
    """The mirror image of q_left, right of the wall (joint 1 = -0.5 rad)."""
    return np.array([-0.5, 0.4, 0.0, -2.0, 0.0, 2.4, 0.8])


@pytest.fixture(scope="module")
def wall_checker():
    return MakePandaCollisionChecker(scene=_wall_scene(), config=PlannerConfig())
