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

from w2s_drake.planning.hard_queries import MakeHardQueries
from w2s_drake.planning.ompl_baseline import OmplRrtConnect
from w2s_drake.planning.path_audit import PathAudit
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


def run(
    quick: bool = False, scenes: str = SCENES, config: PlannerConfig | None = None
) -> dict:
    """Plans the benchmark queries with both planners; figures keyed with units.

    Args:
        quick: 3 scenes per env type instead of 10 (2 goals each).
        scenes: "generator" (the project's scene generator, library meshes and
            primitives) or "primitives" (reaching_queries.MakeBenchmarkScene).
        config: The planner's settings (default: PlannerConfig(), 1 s limit), for
            comparing settings on the same queries.
    """
    if scenes not in SCENE_SOURCES:
        raise ValueError(f"scenes: {scenes!r} is not one of {sorted(SCENE_SOURCES)}")
    _require_ompl()
    config = _config(config)
    sets = MakeReachingQueries(
        scenes_per_type=3 if quick else 10,
        goals_per_scene=2,
        rng=np.random.default_rng(SEED),
        make_checker=lambda scene: MakePandaCollisionChecker(
            scene=scene, config=config
        ),
        make_scene=SCENE_SOURCES[scenes][0],
    )
    figures = {"plan_scene_source": SCENE_SOURCES[scenes][1]}
    figures.update(_run_sets(sets, config, ours="plan", theirs="ompl"))
    return figures


def run_hard(quick: bool = False, config: PlannerConfig | None = None) -> dict:
    """The hard query set (hard_queries.py: deep shelves, boxes, cages, under-table).

    ``w2s bench --only planning_hard``: 15 scenes per family (4 with ``quick``), two
    goals each, the TCP 3-6 cm from the target's centre; default clearance (1 cm).
    Keys as ``run``'s, prefixed ``hard_``; ``config`` as ``run``'s.
    """
    _require_ompl()
    config = _config(config)
    sets = MakeHardQueries(
        scenes_per_family=4 if quick else 15,
        goals_per_scene=2,
        rng=np.random.default_rng(SEED),
        make_checker=lambda scene: MakePandaCollisionChecker(
            scene=scene, config=config
        ),
    )
    return _run_sets(sets, config, ours="hard_plan", theirs="hard_ompl")


def _config(config: PlannerConfig | None) -> PlannerConfig:
    """The benchmark's planner settings: ``config`` or the defaults, 1 s limit."""
    if config is None:
        return PlannerConfig(time_limit=TIME_LIMIT)
    if config.time_limit != TIME_LIMIT:
        raise ValueError(
            f"config.time_limit: the benchmark counts solved within {TIME_LIMIT} s, "
            f"got {config.time_limit}"
        )
    return config


def _require_ompl() -> None:
    if importlib.util.find_spec("ompl") is None:
        raise ImportError(
            "the planning benchmark compares against OMPL: pip install "
            "'w2s_drake[planning-baselines]' (ompl>=2.0)"
        )


def _run_sets(sets, config: PlannerConfig, *, ours: str, theirs: str) -> dict:
    """Plans every query of ``sets`` with both planners and audits what they return.

    Every returned path (ours, OMPL's) and our timed trajectory is audited densely
    (path_audit.py: 2 mm of robot-point travel, Drake's checker padded by exactly
    the clearance): ``*_inside_clearance`` and ``*_in_contact`` count the motions
    found inside the clearance or in contact, ``*_max_depth_mm`` the deepest.
    """
    times, search, ompl, timing, durations, by_family = [], [], [], [], [], {}
    ompl_solved, solved, lengths, checks, ompl_lengths = [], [], [], [], []
    distance_queries = []
    audits = {"path": [], "trajectory": [], "ompl": []}
    # CPU time of this process per query: what the planners cost on a shared
    # machine, where wall time also holds the waits for the other processes.
    ours_cpu, ompl_cpu = [], []
    for k, (checker, queries) in enumerate(sets):
        ompl_planner = OmplRrtConnect(
            checker=checker,
            max_step=config.max_step,
            seed=SEED + 1,  # OMPL: seed > 0
        )
        auditor = PathAudit(
            scene=queries[0].scene, config=config, planning_checker=checker
        )
        for j, query in enumerate(queries):
            family = query.family or f"env{query.scene.env_type}"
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
            distance_queries.append(checker.distance_queries)
            solved.append(result.success and result.planning_time <= TIME_LIMIT)
            times.append(result.planning_time)
            search.append(result.search_time)
            by_family.setdefault(family, ([], []))[0].append(result.planning_time)
            if result.success:
                lengths.append(result.path_length)
                checks.append(result.collision_checks)
                t0 = time.perf_counter()
                timed = TimePath(
                    result.path, checker=checker, smoothing=config.smoothing
                )
                timing.append(time.perf_counter() - t0)
                durations.append(timed.duration)
                audits["path"].append(auditor.audit_path(result.path))
                audits["trajectory"].append(auditor.audit_trajectory(timed.trajectory))
            cpu0 = time.process_time()
            baseline = ompl_planner.plan(query.q_start, query.q_goal, TIME_LIMIT)
            ompl_cpu.append(time.process_time() - cpu0)
            ompl.append(baseline.planning_time)
            ompl_solved.append(
                baseline.success and baseline.planning_time <= TIME_LIMIT
            )
            by_family[family][1].append(baseline.planning_time)
            if baseline.success:
                ompl_lengths.append(path_length(baseline.path))
                audits["ompl"].append(auditor.audit_path(baseline.path))
    figures = {
        f"{ours}_queries": len(times),
        f"{ours}_success_rate": round(float(np.mean(solved)), 4),
        **_stats(ours, times),
        f"{ours}_search_median_ms": round(float(np.median(search)) * 1e3, 2),
        f"{ours}_path_length_median_rad": _median(lengths, 3),
        f"{ours}_collision_checks_median": int(_median(checks, 0)),
        f"{ours}_distance_queries_median": int(np.median(distance_queries)),
        f"{ours}_sphere_bound": bool(config.sphere_bound),
        f"{ours}_timing_median_ms": _median(timing, 2, 1e3),
        f"{ours}_trajectory_duration_median_s": _median(durations, 3),
        f"{ours}_cpu_median_ms": round(float(np.median(ours_cpu)) * 1e3, 2),
        f"{ours}_cpu_p95_ms": round(float(np.percentile(ours_cpu, 95)) * 1e3, 2),
        f"{theirs}_success_rate": round(float(np.mean(ompl_solved)), 4),
        **_stats(theirs, ompl),
        f"{theirs}_cpu_median_ms": round(float(np.median(ompl_cpu)) * 1e3, 2),
        f"{theirs}_cpu_p95_ms": round(float(np.percentile(ompl_cpu, 95)) * 1e3, 2),
        f"{theirs}_path_length_median_rad": _median(ompl_lengths, 3),
        # Ours with shortcutting against OMPL's unshortcut solve: < 1 is faster.
        f"{ours}_vs_ompl_median_ratio": round(
            float(np.median(times) / np.median(ompl)), 3
        ),
        # Like for like: our search (checks, straight edge, RRT-Connect) only.
        f"{ours}_search_vs_ompl_median_ratio": round(
            float(np.median(search) / np.median(ompl)), 3
        ),
        f"{ours}_vs_ompl_cpu_median_ratio": round(
            float(np.median(ours_cpu) / np.median(ompl_cpu)), 3
        ),
        # Load on the machine during the run (1-minute load average / cores).
        f"{ours}_load_per_core": round(os.getloadavg()[0] / (os.cpu_count() or 1), 2),
        f"{ours}_edge_step_rad": round(float(sets[0][0].edge_step), 5),
        f"{ours}_max_displacement_m": round(float(sets[0][0].max_displacement), 4),
    }
    for name, prefix in (("path", ours), ("trajectory", ours), ("ompl", theirs)):
        found = audits[name]
        what = "path" if name != "trajectory" else "trajectorie"
        figures[f"{prefix}_{what}s_audited"] = len(found)
        figures[f"{prefix}_{what}s_inside_clearance"] = sum(
            a.inside_clearance for a in found
        )
        figures[f"{prefix}_{what}s_in_contact"] = sum(a.in_contact for a in found)
        figures[f"{prefix}_{what}s_max_depth_mm"] = round(
            max([a.depth for a in found], default=0.0) * 1e3, 3
        )
    for family, (t_ours, t_ompl) in sorted(by_family.items()):
        figures[f"{ours}_{family}_median_ms"] = round(float(np.median(t_ours)) * 1e3, 2)
        figures[f"{ours}_{family}_success_rate"] = round(
            float(np.mean(np.asarray(t_ours) <= TIME_LIMIT)), 3
        )
        figures[f"{theirs}_{family}_median_ms"] = round(
            float(np.median(t_ompl)) * 1e3, 2
        )
    return figures


def _median(values, digits: int, scale: float = 1.0) -> float:
    """The rounded median of values (times scale); 0 when there are none."""
    return round(float(np.median(values)) * scale, digits) if values else 0.0
