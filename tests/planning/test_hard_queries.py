import math

import numpy as np
import pytest

from w2s_drake.planning.hard_queries import (
    HARD_FAMILIES,
    MakeHardQueries,
    MakeHardScene,
)
from w2s_drake.planning.path_audit import PathAudit
from w2s_drake.planning.planner import MakePandaCollisionChecker, plan
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.robot.panda import Q_HOME
from w2s_drake.scenes.spec import scene_to_yaml


def test_hard_scenes_are_valid_and_seeded():
    for family in HARD_FAMILIES:
        scene, approach = MakeHardScene(family, np.random.default_rng(3))
        again, _ = MakeHardScene(family, np.random.default_rng(3))
        assert scene_to_yaml(scene) == scene_to_yaml(again)
        assert scene.structure and scene.target is not None
        assert np.linalg.norm(approach) == pytest.approx(1.0)
        # Thin parts: every board or bar is at most 2 cm in its thinnest extent.
        assert max(min(p.shape.size) for p in scene.structure) <= 0.02
    with pytest.raises(ValueError, match="family"):
        MakeHardScene("attic", np.random.default_rng(0))


def test_box_query_is_planned_and_passes_the_audit():
    # An iteration budget, no wall clock: the result does not depend on the load.
    config = PlannerConfig(time_limit=math.inf, max_iterations=2000)
    ((checker, queries),) = MakeHardQueries(
        families=("box",),
        scenes_per_family=1,
        goals_per_scene=1,
        rng=np.random.default_rng(0),
        make_checker=lambda s: MakePandaCollisionChecker(scene=s, config=config),
    )
    query = queries[0]
    assert query.family == "box" and np.array_equal(query.q_start, Q_HOME)
    # The goal is close: the TCP 3-6 cm from the target's centre.
    p_target = np.asarray(query.scene.target.X_WO.translation)
    assert np.linalg.norm(query.p_WTcp_goal - p_target) < 0.06 + 0.05 + 1e-9
    result = plan(
        checker=checker,
        q_start=query.q_start,
        q_goal=query.q_goal,
        config=config,
        rng=np.random.default_rng(0),
    )
    assert result.success, result.message
    audit = PathAudit(scene=query.scene, config=config, planning_checker=checker)
    path_audit = audit.audit_path(result.path)
    assert path_audit.samples > len(result.path)
    assert not path_audit.inside_clearance and path_audit.depth == 0.0
    assert not audit.audit_trajectory(result.trajectory).inside_clearance


def test_audit_finds_a_path_through_the_wall(wall_scene, wall_checker, q_left, q_right):
    audit = PathAudit(
        scene=wall_scene(), config=wall_checker.config, planning_checker=wall_checker
    )
    found = audit.audit_path(np.array([q_left, q_right]))
    assert found.inside_clearance and found.in_contact and found.depth > 0.01
