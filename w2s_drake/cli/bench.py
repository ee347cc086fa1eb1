"""``w2s bench``: the project's performance benchmarks.

Each package with benchmarks has a ``benchmarks.py`` whose ``run(quick: bool)`` (or the
function a group names after a colon) returns a dict of figures whose keys name the
figure and its unit (``perception_160x120_ms``).
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import platform

# group -> "module[:function]", the function (default run) taking quick and returning
# dict[str, float | int | str]
GROUPS = {
    "perception": "w2s_drake.station.benchmarks:run_perception",
    "station": "w2s_drake.station.benchmarks",
    "scenes": "w2s_drake.scenes.benchmarks",
    "scene_oracle": "w2s_drake.oracles.benchmarks",
    "planning": "w2s_drake.planning.benchmarks",
    "planning_hard": "w2s_drake.planning.benchmarks:run_hard",
    "skills": "w2s_drake.datasets.benchmarks",
    "bc": "w2s_drake.skills.benchmarks",
    "rollouts": "w2s_drake.affordance.benchmarks",
    "pipeline": "w2s_drake.evaluation.benchmarks",
    "evaluation": "w2s_drake.evaluation.benchmarks:run_evaluation",
}


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (Linux), else platform's guess."""
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or ""


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("bench", help="run the performance benchmarks")
    p.add_argument(
        "--only", default="", help=f"comma-separated groups of {sorted(GROUPS)}"
    )
    p.add_argument("--quick", action="store_true", help="fewer repetitions")
    p.add_argument("--json", action="store_true", help="JSON on the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    groups = [g for g in args.only.split(",") if g] or list(GROUPS)
    unknown = sorted(set(groups) - set(GROUPS))
    if unknown:
        raise ValueError(f"unknown benchmark groups {unknown}; known: {sorted(GROUPS)}")
    figures: dict[str, object] = {
        "machine": f"{platform.machine()} {cpu_model()}".strip(),
        "cpu_count": os.cpu_count(),
    }
    for group in groups:
        module, _, function = GROUPS[group].partition(":")
        bench = getattr(importlib.import_module(module), function or "run")
        results = bench(quick=args.quick)
        for key, value in results.items():
            print(f"{key:48s} {value}")
        figures.update(results)
    if args.json:
        print(json.dumps(figures, sort_keys=True))
    return 0
