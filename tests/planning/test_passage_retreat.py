import math

import numpy as np
import pytest

from w2s_drake.planning.hand_retreat import retreat_along
from w2s_drake.planning.hard_queries import MakeHardQueries
from w2s_drake.planning.passage_retreat import (
    near_pairs,
    passage_retreat,
    slide_direction,
)
from w2s_drake.planning.path_audit import PathAudit
from w2s_drake.planning.planner import MakePandaCollisionChecker, plan
from w2s_drake.planning.planner_config import PlannerConfig


def test_slide_direction_follows_two_walls():
    # Walls at +-y (normals pointing at the hand), the nominal 10 deg off +x.
    d0 = np.array([np.cos(0.17), np.sin(0.17), 0.0])
    G = np.array([[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]])
    d = slide_direction(G, np.array([0.005, 0.03]), d0, step=0.05, keep=0.02)
    # The near wall (+y, 5 mm) must open: the direction turns away from it.
    assert d is not None and d[1] < 0 and d[0] > 0.9
    assert np.linalg.norm(d) == pytest.approx(1.0)
    # Both walls below keep: no slack to open either, so it slides along +x.
    d = slide_direction(G, np.array([0.005, 0.005]), d0, step=0.05, keep=0.02)
    assert d == pytest.approx([1.0, 0.0, 0.0], abs=1e-4)
    # Nothing near: the nominal direction itself.
    assert (
        slide_direction(np.zeros((0, 3)), np.zeros(0), d0, step=0.05, keep=0.02) is d0
    )


def test_slide_direction_is_blocked_by_a_wall_ahead():
    d0 = np.array([1.0, 0.0, 0.0])
    # A wall straight ahead, 2 mm away: any direction within 60 deg closes it.
    G = np.array([[-1.0, 0.0, 0.0]])
    assert slide_direction(G, np.array([0.002]), d0, step=0.05, keep=0.02) is None


@pytest.fixture(scope="module")
def deep_shelf_query():
    """The quick hard set's first deep-shelf query (the bench's seed)."""
    config = PlannerConfig()
    ((checker, queries),) = MakeHardQueries(
        families=("deep_shelf",),
        scenes_per_family=1,
        goals_per_scene=1,
        rng=np.random.default_rng(0),
        make_checker=lambda s: MakePandaCollisionChecker(scene=s, config=config),
    )
    return config, checker, queries[0]


def test_near_pairs_gradients_match_finite_differences(deep_shelf_query):
    _, checker, query = deep_shelf_query
    margins, J = near_pairs(checker, query.q_goal, 0.05)
    assert len(margins) >= 3 and np.all(margins < 0.05)
    rng = np.random.default_rng(0)
    for _ in range(3):
        dq = 1e-4 * rng.standard_normal(7)
        moved, _ = near_pairs(checker, query.q_goal + dq, 0.05)
        if len(moved) == len(margins):
            np.testing.assert_allclose(moved - margins, J @ dq, atol=2e-6, rtol=0.1)


def test_retreat_leaves_the_deep_shelf_certified_and_monotone(deep_shelf_query):
    config, checker, query = deep_shelf_query
    X_WTcp, _ = checker.tcp_pose_and_jacobian(query.q_goal)
    out_W = -X_WTcp.rotation().matrix()[:, 2]
    chain = passage_retreat(checker, query.q_goal, direction_W=out_W, distance=0.35)
    p = np.array([checker.tcp_pose_and_jacobian(q)[0].translation() for q in chain])
    along = (p - p[0]) @ out_W
    # Out of the shelf (25-30 cm needed), every link further out than the last.
    assert along[-1] > 0.25
    assert np.all(np.diff(along) > 0.02)
    # The dense audit (2 mm of travel, its own checker) finds every link clear.
    audit = PathAudit(scene=query.scene, config=config, planning_checker=checker)
    found = audit.audit_path(chain)
    assert not found.inside_clearance and found.depth == 0.0
    # The fixed-direction retreat stops inside (the side wall).
    fixed = retreat_along(checker, query.q_goal, direction_W=out_W, distance=0.35)
    p_fixed = checker.tcp_pose_and_jacobian(fixed[-1])[0].translation()
    assert (p_fixed - p[0]) @ out_W < 0.2


@pytest.mark.slow
def test_deep_shelf_query_is_planned_and_passes_the_audit(deep_shelf_query):
    config, checker, query = deep_shelf_query
    result = plan(
        checker=checker,
        q_start=query.q_start,
        q_goal=query.q_goal,
        # An iteration budget, no wall clock: the result does not depend on the
        # load (the sliding retreat alone solves it, docs/planning.md).
        config=PlannerConfig(time_limit=math.inf, max_iterations=2000),
        rng=np.random.default_rng(0),
    )
    assert result.success, result.message
    audit = PathAudit(scene=query.scene, config=config, planning_checker=checker)
    assert not audit.audit_path(result.path).inside_clearance
    assert not audit.audit_trajectory(result.trajectory).inside_clearance
