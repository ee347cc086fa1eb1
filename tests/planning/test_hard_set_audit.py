"""The bench's quick hard set, planned on an iteration budget and audited densely.

Issue 20's "done when": no returned path is in contact or inside its clearance on
the bench's query sets, checked densely (path_audit.py, the bench's own audit). The
bench itself (benchmarks.run_hard) counts solved within 1 s of wall time and so
measures the machine's load as much as the planner; this test plans the same
queries on a clock-free budget, so it gives the same answer on any machine.
"""

import math

import numpy as np
import pytest

from w2s_drake.planning.benchmarks import SEED
from w2s_drake.planning.hard_queries import MakeHardQueries
from w2s_drake.planning.path_audit import PathAudit
from w2s_drake.planning.planner import MakePandaCollisionChecker, plan
from w2s_drake.planning.planner_config import PlannerConfig

# No wall clock; 150 RRT-Connect iterations is about 1 s of CPU on the project's
# 2-core machine (81-131 iterations per CPU second, docs/planning.md), the budget
# of the figure below.
BUDGET = PlannerConfig(time_limit=math.inf, max_iterations=150)
# docs/planning.md, "Sliding retreat (issue 20, item 4): measured": the quick hard
# set (28 queries) was 28 / 28 solved within 1 s of CPU with the default 35 cm
# sliding retreat. Allowed here: two queries fewer.
DOCS_QUICK_SOLVED = 28 / 28
MARGIN = 2 / 28


def plan_and_audit(sets, config: PlannerConfig) -> tuple[int, int, list[str]]:
    """Plans every query of ``sets`` as the bench does and audits what comes back.

    Returns (queries, solved, problems): each problem names a query whose path or
    timed trajectory the dense audit found inside the clearance or in contact.
    """
    queries = solved = 0
    problems = []
    for k, (checker, scene_queries) in enumerate(sets):
        auditor = PathAudit(
            scene=scene_queries[0].scene, config=config, planning_checker=checker
        )
        for j, query in enumerate(scene_queries):
            queries += 1
            result = plan(
                checker=checker,
                q_start=query.q_start,
                q_goal=query.q_goal,
                config=config,
                rng=np.random.default_rng([SEED, k, j]),  # The bench's seeds.
            )
            if not result.success:
                continue
            solved += 1
            for what, audit in (
                ("path", auditor.audit_path(result.path)),
                ("trajectory", auditor.audit_trajectory(result.trajectory)),
            ):
                if audit.inside_clearance or audit.in_contact or audit.depth > 0:
                    problems.append(
                        f"{query.family} scene {k} goal {j}: {what} "
                        f"{audit.depth * 1e3:.2f} mm deep into the clearance"
                        + (", in contact" if audit.in_contact else "")
                    )
    return queries, solved, problems


@pytest.mark.slow
def test_quick_hard_set_is_solved_and_passes_the_dense_audit():
    # The bench's quick hard set: run_hard(quick=True)'s scenes, goals and seeds.
    sets = MakeHardQueries(
        scenes_per_family=4,
        goals_per_scene=2,
        rng=np.random.default_rng(SEED),
        make_checker=lambda s: MakePandaCollisionChecker(scene=s, config=BUDGET),
    )
    queries, solved, problems = plan_and_audit(sets, BUDGET)
    assert queries == 28  # The set the docs' figure is for.
    assert not problems, problems
    assert solved / queries >= DOCS_QUICK_SOLVED - MARGIN, f"{solved} / {queries}"
