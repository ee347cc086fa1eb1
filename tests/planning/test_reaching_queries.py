import math

import numpy as np
import pytest

from w2s_drake.planning import benchmarks
from w2s_drake.planning.planner import MakePandaCollisionChecker
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.planning.reaching_queries import MakeReachingQueries
from w2s_drake.robot.panda import Q_HOME


def _queries(seed):
    config = PlannerConfig()
    return MakeReachingQueries(
        scenes_per_type=1,
        goals_per_scene=1,
        rng=np.random.default_rng(seed),
        make_checker=lambda s: MakePandaCollisionChecker(scene=s, config=config),
    )


def test_one_free_query_per_env_type_near_the_target():
    sets = _queries(0)
    assert [q.scene.env_type for _, qs in sets for q in qs] == [1, 2, 3, 4, 5, 6]
    for checker, (query,) in sets:
        np.testing.assert_array_equal(query.q_start, Q_HOME)
        assert checker.check_configs(np.stack([query.q_start, query.q_goal])).all()
        X_WTcp, _ = checker.tcp_pose_and_jacobian(query.q_goal)
        p_target = np.asarray(query.scene.target.X_WO.translation)
        # The TCP is 6-12 cm from the target's centre (+ half its height from above).
        assert np.linalg.norm(X_WTcp.translation() - p_target) < 0.22
        # The hand points at the target (within the IK's 15 degrees + tolerance).
        z_hand = X_WTcp.rotation().matrix()[:, 2]
        to_target = p_target - X_WTcp.translation()
        cos = z_hand @ to_target / np.linalg.norm(to_target)
        assert cos > np.cos(np.deg2rad(30))


def test_queries_are_deterministic():
    a, b = _queries(5), _queries(5)
    for (_, qa), (_, qb) in zip(a, b, strict=True):
        np.testing.assert_array_equal(qa[0].q_goal, qb[0].q_goal)


@pytest.mark.slow
def test_quick_benchmark_figures():
    figures = benchmarks.run(quick=True, scenes="primitives")
    assert figures["plan_queries"] == 36
    for key in ("plan_median_ms", "plan_p95_ms", "ompl_median_ms"):
        assert figures[key] > 0
    assert 0.0 <= figures["plan_success_rate"] <= 1.0
    assert figures["plan_vs_ompl_median_ratio"] == pytest.approx(
        figures["plan_median_ms"] / figures["ompl_median_ms"], rel=0.05
    )
    # Every returned motion was audited densely, and none entered the clearance.
    assert figures["plan_paths_audited"] > 0 and figures["ompl_paths_audited"] > 0
    assert figures["plan_trajectories_audited"] == figures["plan_paths_audited"]
    for who in ("plan_paths", "plan_trajectories", "ompl_paths"):
        assert figures[f"{who}_inside_clearance"] == 0
        assert figures[f"{who}_in_contact"] == 0
    assert figures["plan_env4_success_rate"] >= 0
    with pytest.raises(ValueError, match="scenes"):
        benchmarks.run(quick=True, scenes="nope")


@pytest.mark.slow
def test_generated_scene_queries_are_planned():
    # The generator's scenes (library meshes as convex pieces, structures) go through
    # the same planner; an open-top box is quick to generate.
    from w2s_drake.planning.planner import plan
    from w2s_drake.planning.reaching_queries import GeneratedScene

    # An iteration budget, no wall clock: the result does not depend on the load.
    config = PlannerConfig(time_limit=math.inf, max_iterations=2000)
    ((checker, queries),) = MakeReachingQueries(
        env_types=(4,),
        scenes_per_type=1,
        goals_per_scene=2,
        rng=np.random.default_rng(0),
        make_checker=lambda s: MakePandaCollisionChecker(scene=s, config=config),
        make_scene=GeneratedScene,
    )
    assert queries[0].scene.env_type == 4 and queries[0].scene.structure
    for k, query in enumerate(queries):
        result = plan(
            checker=checker,
            q_start=query.q_start,
            q_goal=query.q_goal,
            config=config,
            rng=np.random.default_rng(k),
            timed=False,
        )
        assert result.success, result.message
        assert checker.check_edges(result.path[:-1], result.path[1:]).all()
