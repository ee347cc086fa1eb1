"""Planning benchmark (``w2s bench --only planning``): our planner against OMPL.

A fixed, seeded set of reaching queries in the six environment types
(reaching_queries.py: start at Q_HOME, goal an IK pre-grasp near the target) is planned
by our RRT-Connect (+ straight-edge try, hand retreat seeds, shortcutting) and, in the
same run on the same checkers, by OMPL's RRT-Connect. Planning time is wall clock per
query (``*_ms``; a query counts as solved when it succeeds within the 1 s limit), also
given as this process's CPU time (``*_cpu_*_ms``), which the other jobs on a shared
machine do not inflate.
"""

from __future__ import annotations

import importlib.util
import os
import time

import numpy as np

from w2s_drake.planning.ompl_baseline import OmplRrtConnect
from w2s_drake.planning.planner import MakePandaCollisionChecker, plan
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.planning.reaching_queries import (
    GeneratedScene,
    MakeBenchmarkScene,
    MakeReachingQueries,
)
from w2s_drake.planning.shortcutting import path_length
from w2s_drake.planning.time_parameterisation import TimePath

SEED = 0
TIME_LIMIT = 1.0  # s, per query
# scenes= choice -> (scene maker, description).
SCENE_SOURCES = {
    "generator": (GeneratedScene, "scenes.generator (env types 1-6, seeded)"),
    "primitives": (MakeBenchmarkScene, "hand-made primitive scenes (reaching_queries)"),
}
SCENES = "generator"


def _stats(prefix: str, times_s: list[float]) -> dict:
    ms = np.asarray(times_s) * 1e3
    return {
        f"{prefix}_median_ms": round(float(np.median(ms)), 2),
        f"{prefix}_p95_ms": round(float(np.percentile(ms, 95)), 2),
        f"{prefix}_max_ms": round(float(ms.max()), 2),
    }


def run(quick: bool = False, scenes: str = SCENES) -> dict:
    """Plans the benchmark queries with both planners; figures keyed with units.

    Args:
        quick: 3 scenes per env type instead of 10 (2 goals each).
        scenes: "generator" (the project's scene generator, library meshes and
            primitives) or "primitives" (reaching_queries.MakeBenchmarkScene).
    """
    if scenes not in SCENE_SOURCES:
        raise ValueError(f"scenes: {scenes!r} is not one of {sorted(SCENE_SOURCES)}")
    if importlib.util.find_spec("ompl") is None:
        raise ImportError(
            "the planning benchmark compares against OMPL: pip install "
            "'w2s_drake[planning-baselines]' (ompl>=2.0)"
        )
    config = PlannerConfig(time_limit=TIME_LIMIT)
    rng = np.random.default_rng(SEED)
    sets = MakeReachingQueries(
        scenes_per_type=3 if quick else 10,
        goals_per_scene=2,
        rng=rng,
        make_checker=lambda scene: MakePandaCollisionChecker(
            scene=scene, config=config
        ),
        make_scene=SCENE_SOURCES[scenes][0],
    )
    ours, search, ompl, timing, durations, by_type = [], [], [], [], [], {}
    ompl_solved, solved, lengths, checks, ompl_lengths = [], [], [], [], []
    # CPU time of this process per query: what the planners cost on a shared
    # machine, where wall time also holds the waits for the other processes.
    ours_cpu, ompl_cpu = [], []
    for k, (checker, queries) in enumerate(sets):
        ompl_planner = OmplRrtConnect(
            checker=checker,
            max_step=config.max_step,
            seed=SEED + 1,  # OMPL: seed > 0
        )
        for j, query in enumerate(queries):
            cpu0 = time.process_time()
            result = plan(
                checker=checker,
                q_start=query.q_start,
                q_goal=query.q_goal,
                config=config,
                rng=np.random.default_rng([SEED, k, j]),
                timed=False,
            )
            ours_cpu.append(time.process_time() - cpu0)
            ok = result.success and result.planning_time <= TIME_LIMIT
            solved.append(ok)
            ours.append(result.planning_time)
            search.append(result.search_time)
            by_type.setdefault(query.scene.env_type, ([], []))[0].append(
                result.planning_time
            )
            if result.success:
                lengths.append(result.path_length)
                checks.append(result.collision_checks)
                t0 = time.perf_counter()
                timed = TimePath(
                    result.path, checker=checker, smoothing=config.smoothing
                )
                timing.append(time.perf_counter() - t0)
                durations.append(timed.duration)
            cpu0 = time.process_time()
            baseline = ompl_planner.plan(query.q_start, query.q_goal, TIME_LIMIT)
            ompl_cpu.append(time.process_time() - cpu0)
            ompl.append(baseline.planning_time)
            ompl_solved.append(
                baseline.success and baseline.planning_time <= TIME_LIMIT
            )
            by_type[query.scene.env_type][1].append(baseline.planning_time)
            if baseline.success:
                ompl_lengths.append(path_length(baseline.path))
    figures = {
        "plan_scene_source": SCENE_SOURCES[scenes][1],
        "plan_queries": len(ours),
        "plan_success_rate": round(float(np.mean(solved)), 4),
        **_stats("plan", ours),
        "plan_search_median_ms": round(float(np.median(search)) * 1e3, 2),
        "plan_path_length_median_rad": round(float(np.median(lengths)), 3),
        "plan_collision_checks_median": int(np.median(checks)),
        "plan_timing_median_ms": round(float(np.median(timing)) * 1e3, 2),
        "plan_trajectory_duration_median_s": round(float(np.median(durations)), 3),
        "plan_cpu_median_ms": round(float(np.median(ours_cpu)) * 1e3, 2),
        "plan_cpu_p95_ms": round(float(np.percentile(ours_cpu, 95)) * 1e3, 2),
        "ompl_success_rate": round(float(np.mean(ompl_solved)), 4),
        **_stats("ompl", ompl),
        "ompl_cpu_median_ms": round(float(np.median(ompl_cpu)) * 1e3, 2),
        "ompl_cpu_p95_ms": round(float(np.percentile(ompl_cpu, 95)) * 1e3, 2),
        "ompl_path_length_median_rad": round(float(np.median(ompl_lengths)), 3),
        # Ours with shortcutting against OMPL's unshortcut solve: < 1 is faster.
        "plan_vs_ompl_median_ratio": round(float(np.median(ours) / np.median(ompl)), 3),
        # Like for like: our search (checks, straight edge, RRT-Connect) only.
        "plan_search_vs_ompl_median_ratio": round(
            float(np.median(search) / np.median(ompl)), 3
        ),
        "plan_vs_ompl_cpu_median_ratio": round(
            float(np.median(ours_cpu) / np.median(ompl_cpu)), 3
        ),
        # Load on the machine during the run (1-minute load average / cores).
        "plan_load_per_core": round(os.getloadavg()[0] / (os.cpu_count() or 1), 2),
        "plan_edge_step_rad": round(float(sets[0][0].edge_step), 5),
        "plan_max_displacement_m": round(float(sets[0][0].max_displacement), 4),
    }
    for env_type, (t_ours, t_ompl) in sorted(by_type.items()):
        figures[f"plan_env{env_type}_median_ms"] = round(
            float(np.median(t_ours)) * 1e3, 2
        )
        figures[f"ompl_env{env_type}_median_ms"] = round(
            float(np.median(t_ompl)) * 1e3, 2
        )
    return figures
