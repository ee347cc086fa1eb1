"""A held object as robot geometry (planning.HandAttachment): welded to the TCP at
its grasp it moves with the hand, the checker finds its collisions with the scene
(which the bare hand does not have), its contact with the fingers holding it is not
a collision, and a plan carrying it keeps it clear of the scene."""

import math

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from w2s_drake.planning.collision_checker import HandAttachment
from w2s_drake.planning.planner import MakePandaCollisionChecker, plan
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp

# The box between the fingers, 2 cm past the TCP along its approach axis (E's z).
HELD = HandAttachment(name="target", X_EO=RigidTransform([0.0, 0.0, 0.02]), width=0.042)


def _scene(p_WObstacle):
    def box(name, p, size, **kw):
        return sp.SceneObject(
            name=name, shape=sp.Box(size=size), X_WO=Transform(RigidTransform(p)), **kw
        )

    return sp.SceneSpec(
        env_type=1,
        task="place",
        target=box("target", [0.3, 0.42, 0.04], [0.04, 0.04, 0.08]),
        container=box("container", [0.55, 0.0, 0.01], [0.2, 0.2, 0.02], fixed=True),
        obstacles=[box("block", p_WObstacle, [0.06, 0.06, 0.06])],
    )


def _tcp(q):
    checker = MakePandaCollisionChecker(scene=None, config=PlannerConfig())
    return checker.tcp_pose_and_jacobian(q)[0]


def test_the_held_object_collides_where_the_bare_hand_does_not():
    X_WE = _tcp(panda.Q_HOME)
    # A 6 cm block 9.5 cm past the TCP: the bare fingers are over 5 cm clear of
    # it, the held box (to 6 cm past the TCP) 5 mm, inside the 1 cm clearance.
    scene = _scene(X_WE @ np.array([0.0, 0.0, 0.095]))
    config = PlannerConfig(clearance=0.01)
    bare = MakePandaCollisionChecker(scene=scene, config=config)
    holding = MakePandaCollisionChecker(scene=scene, config=config, attached=HELD)
    assert bare.check_config(panda.Q_HOME)
    assert not holding.check_config(panda.Q_HOME)
    pairs = {tuple(sorted(p[:2])) for p in holding.colliding_pairs(panda.Q_HOME)}
    assert any("target" in a + b and "block" in a + b for a, b in pairs), pairs
    # The grasp itself (fingers and hand on the held box) is no collision: far
    # from the block, the arm holding it is free.
    far = MakePandaCollisionChecker(
        scene=_scene([0.2, -0.5, 0.03]), config=config, attached=HELD
    )
    assert far.check_config(panda.Q_HOME)
    assert far.checker.IsPartOfRobot(far.checker.plant().GetBodyByName("target"))


def test_a_bad_attachment_is_refused():
    with pytest.raises(ValueError, match="not in the scene"):
        MakePandaCollisionChecker(
            scene=_scene([0.2, -0.5, 0.03]),
            config=PlannerConfig(),
            attached=HandAttachment(name="mug", X_EO=RigidTransform(), width=0.04),
        )


def test_a_plan_carrying_the_held_object_keeps_it_clear():
    scene = _scene([0.2, -0.5, 0.03])
    # An iteration budget, no wall clock: the plan does not depend on the load.
    config = PlannerConfig(time_limit=math.inf, max_iterations=2000)
    checker = MakePandaCollisionChecker(scene=scene, config=config, attached=HELD)
    q_goal = panda.Q_HOME + np.array([0.5, 0.3, 0.0, 0.2, 0.0, -0.2, 0.0])
    result = plan(
        checker=checker,
        q_start=panda.Q_HOME,
        q_goal=q_goal,
        config=config,
        rng=np.random.default_rng(0),
    )
    assert result.success, result.message
    assert checker.check_configs(np.asarray(result.path)).all()
