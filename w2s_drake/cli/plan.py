"""``w2s plan``: plan a collision-free joint path in a scene.

    w2s plan --scene scene.yaml --start=home --goal=0.3,-0.2,0,-2.2,0,2,0.8 --json

Exit status: 0 solved, 1 no plan (the failure reason says why), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import math

# The parser is built without Drake, numpy or the planner (``w2s --help`` stays
# fast); these mirror planner_config.SMOOTHING, 2 * panda.FINGER_MAX and
# PlannerConfig().max_iterations, and a test keeps them equal.
SMOOTHING = ("none", "spline", "kto")
MAX_FINGER_WIDTH = 0.08
MAX_ITERATIONS = 20_000


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "plan",
        help="plan a collision-free joint path in a scene",
        description=(
            "Plans a collision-free path of the Panda's 7 arm joints from --start to "
            "--goal in a scene (RRT-Connect on Drake's collision checker, "
            "shortcutting, Toppra timing). Write negative leading values as "
            "--start=-0.5,... so they are not read as options."
        ),
    )
    p.add_argument("--scene", required=True, help="scene YAML (SceneSpec)")
    p.add_argument(
        "--start", required=True, help="7 joint angles q1,...,q7 in rad, or 'home'"
    )
    p.add_argument(
        "--goal", required=True, help="7 joint angles q1,...,q7 in rad, or 'home'"
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--config", default="", help="PlannerConfig YAML (optional)")
    p.add_argument(
        "--time-limit",
        type=float,
        help="wall-clock seconds (default 1; inf: no clock, the iteration cap only)",
    )
    # Read as text and checked in _config, not by argparse: a bad value is then
    # one line (JSON with --json) with exit status 2, as a bad PlannerConfig is.
    p.add_argument(
        "--max-iterations",
        metavar="N",
        help=f"cap on RRT-Connect iterations, a positive integer (default "
        f"{MAX_ITERATIONS}); with --time-limit inf the only budget, the same result "
        "at any load",
    )
    p.add_argument(
        "--clearance",
        type=float,
        help="distance the robot keeps from the scene, m (default 0.01; 0 allows "
        "touching, for grasp-like goals next to objects)",
    )
    p.add_argument(
        "--self-clearance",
        type=float,
        help="distance between the robot's own links, m (default 0)",
    )
    p.add_argument(
        "--finger-width",
        type=float,
        help=f"finger opening during the motion, both fingers together, m "
        f"(0 to {MAX_FINGER_WIDTH:g}; default {MAX_FINGER_WIDTH:g}, fully open)",
    )
    p.add_argument("--smoothing", choices=SMOOTHING, help="default: spline")
    p.add_argument("--no-timing", action="store_true", help="skip Toppra timing")
    p.add_argument("--json", action="store_true", help="JSON on the last line")
    p.set_defaults(func=run)


def parse_configuration(text: str, name: str):
    """'home' or 7 comma-separated numbers -> (7,) rad.

    Raises:
        MalformedQueryError: wrong count, not a number, NaN or infinite.
    """
    from w2s_drake.planning.planner import MalformedQueryError, as_configuration
    from w2s_drake.robot.panda import Q_HOME

    text = text.strip()
    if text.lower() == "home":
        return Q_HOME.copy()
    parts = [p.strip() for p in text.split(",")]
    values = []
    for k, part in enumerate(parts):
        try:
            values.append(float(part))
        except ValueError:
            raise MalformedQueryError(
                f"{name}: entry {k + 1} {part!r} is not a number (in {text!r})"
            ) from None
    if len(values) != 7:
        raise MalformedQueryError(
            f"{name}: need 7 comma-separated joint angles, got {len(values)} ({text!r})"
        )
    if not all(math.isfinite(v) for v in values):
        raise MalformedQueryError(f"{name}: has non-finite entries ({text!r})")
    return as_configuration(values, name)


def _config(args: argparse.Namespace):
    from w2s_drake.fileio import load_yaml_typed
    from w2s_drake.planning.planner_config import PlannerConfig

    config = PlannerConfig()
    if args.config:
        # Checked like any other PlannerConfig (load_yaml_typed runs __post_init__).
        config = load_yaml_typed(PlannerConfig, path=args.config)
    overrides = {
        "time_limit": args.time_limit,
        "max_iterations": _positive_int(args.max_iterations, "--max-iterations"),
        "clearance": args.clearance,
        "self_clearance": args.self_clearance,
        "finger_width": args.finger_width,
        "smoothing": args.smoothing,
    }
    values = {k: v for k, v in overrides.items() if v is not None}
    if values:
        config = PlannerConfig(**{**config.__dict__, **values})
    return config


def _positive_int(text: str | None, flag: str) -> int | None:
    """None, or ``text`` as a positive integer.

    Raises:
        ValueError: not a whole number, or below 1 (one line naming ``flag``).
    """
    if text is None:
        return None
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise ValueError(f"{flag}: must be a positive integer, got {text!r}")
    return value


def _fail_input(args: argparse.Namespace, message: str) -> int:
    if args.json:
        print(
            json.dumps(
                {
                    "success": False,
                    "failure_reason": "malformed_input",
                    "message": message,
                }
            )
        )
    else:
        print(f"w2s plan: error: {message}")
    return 2


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from w2s_drake.planning.planner import (
        MakePandaCollisionChecker,
        MalformedQueryError,
        plan,
    )
    from w2s_drake.scenes.scene_file import load_scene
    from w2s_drake.scenes.spec import SceneSpecError

    # 1. Inputs: the query vectors, the planner settings and the scene.
    try:
        q_start = parse_configuration(args.start, "start")
        q_goal = parse_configuration(args.goal, "goal")
        config = _config(args)
        scene = load_scene(args.scene)
    except (MalformedQueryError, SceneSpecError, ValueError, OSError) as e:
        return _fail_input(args, str(e))
    # 2. The scene's collision checker, then the plan.
    checker = MakePandaCollisionChecker(scene=scene, config=config)
    result = plan(
        checker=checker,
        q_start=q_start,
        q_goal=q_goal,
        config=config,
        rng=np.random.default_rng(args.seed),
        timed=not args.no_timing,
    )
    # 3. Report.
    summary = result.to_json()
    summary["seed"] = args.seed
    summary["edge_step_rad"] = checker.edge_step
    summary["clearance_m"] = config.clearance
    summary["self_clearance_m"] = config.self_clearance
    summary["finger_width_m"] = config.finger_width
    if args.json:
        print(json.dumps(summary))
    else:
        _print_human(summary)
    return 0 if result.success else 1


def _print_human(s: dict) -> None:
    if s["success"]:
        print("success: True")
    else:
        print(f"success: False ({s['failure_reason']}: {s['message']})")
    print(
        f"planning time: {s['planning_time_s'] * 1e3:.1f} ms "
        f"(search {s['search_time_s'] * 1e3:.1f} ms)"
    )
    print(
        f"collision checks: {s['collision_checks']} configurations "
        f"(queried as {s['config_checks']} configurations, {s['edge_checks']} edges)"
    )
    if not s["success"]:
        return
    print(
        f"path length: {s['path_length_rad']:.3f} rad, {s['num_waypoints']} waypoints"
    )
    if s["timing_method"]:
        print(
            f"trajectory: {s['duration_s']:.3f} s ({s['timing_method']}, "
            f"timed in {s['timing_time_s'] * 1e3:.1f} ms)"
        )
    print("path (rad):")
    for q in s["path"]:
        print("  " + ", ".join(f"{v:+.4f}" for v in q))
