"""``w2s evaluate``: the methods against one another on the same scenes, by env
type over seeds (issue 17; docs/evaluation.md).

    w2s evaluate --task grasp --methods naive,affordance,affordance-privileged \\
        --env-types 1-6 --seeds 0-5 --episodes 20 --out out/eval_grasp \\
        --backend ray --workers 2
    w2s evaluate --task place --methods naive,affordance --env-types 1-6 \\
        --seeds 0-5 --episodes 20 --out out/eval_place   # the held object in hand
    w2s evaluate --summarise out/eval_grasp      # summary.json + plots again
    w2s evaluate --replay out/eval_grasp --key naive/env3/seed0/ep1 \\
        --video out/naive_env3.mp4
    w2s evaluate --film out/eval_grasp           # a success and a failure per
                                                 # method in env types 3 and 6

Rerun the same command to resume (after kill -9 too). Exit status: 0 done, 1 some
episodes ended in errors (not counted; a rerun runs them) or a replay differed
from its recorded outcome, 2 bad input, 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from w2s_drake.executor import ExecutorConfig, add_executor_arguments

# evaluation/methods.METHODS' names (a copy: the parser imports no Drake; a test
# keeps them equal).
METHOD_NAMES = (
    "naive",
    "cvae",
    "bc2-ee",
    "bc2-joint",
    "bc-ee",
    "bc-joint",
    "affordance",
    "affordance-privileged",
)
# What --methods runs by default.
DEFAULT_METHODS = ("naive", "affordance", "affordance-privileged")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "evaluate",
        help="methods x env types x seeds x episodes on the same scenes; plots, videos",
        description=(
            "Runs every method on the same oracle-validated scenes (one per env type, "
            "seed and episode) through the deployed pipeline; writes results.jsonl "
            "(resumable), summary.json and plots/*.png to --out. Methods: "
            + ", ".join(METHOD_NAMES)
            + " (w2s_drake/evaluation/methods.py; docs/evaluation.md says which "
            "baselines are not built yet). --task place runs naive, affordance and "
            "affordance-privileged (the place models by default: "
            "models/skills/place_cpu; no place affordance model is shipped yet, "
            "name one with --affordance), each scene with its held object in the "
            "hand at the grasp the place oracle's check validated."
        ),
    )
    p.add_argument(
        "--task",
        default="grasp",
        help="grasp (default) or place (naive and ours only; the task's shipped "
        "models by default)",
    )
    p.add_argument(
        "--methods",
        default=",".join(DEFAULT_METHODS),
        help="comma-separated registry names (evaluation/methods.py; default "
        + ",".join(DEFAULT_METHODS)
        + ")",
    )
    p.add_argument("--env-types", default="1-6", help="e.g. 1-6 or 3,6")
    p.add_argument("--seeds", default="0-5", help="e.g. 0-5 (means and stds over them)")
    p.add_argument(
        "--episodes", type=int, default=20, help="scenes per env type and seed"
    )
    p.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    p.add_argument("--split", default="test", help="object split (default test)")
    p.add_argument(
        "--skill", default="", help="skill checkpoint (default models/skills/TASK_cpu)"
    )
    p.add_argument(
        "--affordance",
        default="",
        help="affordance checkpoint (default models/affordance/TASK_cpu)",
    )
    p.add_argument("--cvae", default="", help="CVAE checkpoint directory (cvae)")
    p.add_argument("--bc2-ee", default="", help="BC2-EE policy checkpoint (bc2-ee)")
    p.add_argument(
        "--bc2-joint", default="", help="BC2-joint policy checkpoint (bc2-joint)"
    )
    p.add_argument("--bc-ee", default="", help="end-to-end BC-EE checkpoint (bc-ee)")
    p.add_argument(
        "--bc-joint", default="", help="end-to-end BC-joint checkpoint (bc-joint)"
    )
    p.add_argument("--out", default="", help="results directory")
    add_executor_arguments(p)
    p.add_argument(
        "--worker-fn", default="", help="module:function running one episode (tests)"
    )
    modes = p.add_mutually_exclusive_group()
    modes.add_argument(
        "--summarise", metavar="DIR", default="", help="summary and plots from DIR"
    )
    modes.add_argument(
        "--replay", metavar="DIR", default="", help="run DIR's --key again, filmed"
    )
    modes.add_argument(
        "--film", metavar="DIR", default="", help="film chosen episodes of DIR"
    )
    p.add_argument("--key", default="", help="--replay: e.g. naive/env3/seed0/ep1")
    p.add_argument("--video", default="", help="--replay: the .mp4 to write")
    p.add_argument(
        "--film-env-types", default="3,6", help="--film: env types (default 3,6)"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="JSON on the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.summarise:
        return _summarise(args)
    if args.replay:
        return _replay(args)
    if args.film:
        return _film(args)
    return _evaluate(args)


def _evaluate(args: argparse.Namespace) -> int:
    from w2s_drake.evaluation.method_evaluation import (
        WORKER_FN,
        EvaluationConfig,
        evaluate,
        parse_range,
    )
    from w2s_drake.evaluation.method_summary import format_table
    from w2s_drake.evaluation.methods import parse_methods
    from w2s_drake.pipeline import PipelineConfig

    if not args.out:
        raise ValueError("--out: name the results directory")
    # The task's shipped models (PipelineConfig's defaults are grasp's).
    pipeline = PipelineConfig.for_task(args.task)
    if args.skill:
        pipeline.skill = args.skill
    if args.affordance:
        pipeline.affordance = args.affordance
    if args.cvae:
        pipeline.cvae = args.cvae
    if args.bc2_ee:
        pipeline.bc2_ee = args.bc2_ee
    if args.bc2_joint:
        pipeline.bc2_joint = args.bc2_joint
    if args.bc_ee:
        pipeline.bc_ee = args.bc_ee
    if args.bc_joint:
        pipeline.bc_joint = args.bc_joint
    config = EvaluationConfig(
        task=args.task,
        methods=parse_methods(args.methods),
        env_types=parse_range(args.env_types, "--env-types"),
        seeds=parse_range(args.seeds, "--seeds"),
        episodes=args.episodes,
        seed=args.seed,
        split=args.split,
        out=args.out,
        pipeline=pipeline,
        executor=ExecutorConfig.from_arguments(args),
        worker_fn=args.worker_fn or WORKER_FN,
    )
    report = evaluate(config, progress=not args.no_progress)
    summary = report["summary"]
    if report["repaired"]:
        print("w2s evaluate: dropped a torn last line of results.jsonl (rerun it)")
    print(format_table(summary))
    print(
        f"{summary['episodes']} episodes, {summary['no_scene']} scenes not "
        f"generated, {summary['errors']} errors; ran {report['ran']} in "
        f"{report['wall_s']:.0f} s ({report['episodes_per_minute']:.1f} episodes/min)"
    )
    for key, error in sorted(report["errors"].items()):
        print(f"  {key}: {error}", file=sys.stderr)
    print(f"results: {config.out}")
    if args.json:
        print(json.dumps(report, sort_keys=True))
    return 1 if report["errors"] else 0


def _summarise(args: argparse.Namespace) -> int:
    from w2s_drake.evaluation.method_evaluation import summarise_directory
    from w2s_drake.evaluation.method_summary import format_table

    summary = summarise_directory(Path(args.summarise))
    print(format_table(summary))
    print(f"summary: {Path(args.summarise) / 'summary.json'}")
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    return 0


def _replay(args: argparse.Namespace) -> int:
    from w2s_drake.evaluation.method_videos import replay

    if not args.key or not args.video:
        raise ValueError("--replay needs --key and --video")
    report = replay(Path(args.replay), args.key, Path(args.video))
    row = report["row"]
    print(
        f"{report['key']}: recorded {report['recorded']}, replayed "
        f"{report['replayed']}"
        + (f" ({row['failure_reason']})" if not row["success"] else "")
    )
    if Path(args.video).is_file():
        print(f"video: {args.video}")
    else:
        print("no video: the episode ended before the reach (nothing to film)")
    if args.json:
        print(json.dumps({k: v for k, v in report.items() if k != "row"}))
    return 0 if report["same"] else 1


def _film(args: argparse.Namespace) -> int:
    from w2s_drake.evaluation.method_evaluation import parse_range
    from w2s_drake.evaluation.method_videos import film

    index = film(
        Path(args.film),
        env_types=parse_range(args.film_env_types, "--film-env-types"),
        executor=ExecutorConfig.from_arguments(args),
        progress=not args.no_progress,
    )
    for entry in index:
        print(
            f"{entry['key']} ({entry['kind']}): {entry['video']}; recorded "
            f"{entry['recorded']}, replayed {entry['replayed']}"
        )
    if args.json:
        print(json.dumps(index))
    return 0 if all(e["replayed"] != "error" for e in index) else 1
