"""``w2s demos``: record expert demonstrations into a resumable HDF5 dataset.

    w2s demos --task grasp --episodes 200 --out out/demos/grasp --workers 2 \
        --backend ray --json

Runs ``--episodes`` oracle episodes (indices 0..N-1, seeded from ``--seed``); the
successful ones become demos. Running the same command again after an interruption
resumes the run; a shard found truncated or corrupt on resume is moved aside (said
on stderr) and its episodes recorded again. A directory with shards but no
manifest.json is refused; ``--rebuild-manifest`` makes one from the shards, then
resumes. Exit status: 0 done, 2 bad input, 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import sys

from w2s_drake.cli.tasks import TASKS
from w2s_drake.executor import ExecutorConfig, add_executor_arguments


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "demos",
        help="record expert demonstrations (resumable HDF5 shards + manifest)",
        description=(
            "Attempts --episodes oracle episodes and writes the successful ones as "
            "demos to --out (docs/datasets.md describes the layout). Rerun the same "
            "command to resume an interrupted run."
        ),
    )
    p.add_argument("--task", required=True, help=f"one of {', '.join(TASKS)}")
    p.add_argument("--episodes", required=True, type=int, help="episodes attempted")
    p.add_argument("--out", required=True, help="dataset directory")
    p.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    p.add_argument("--split", default="train", help="object split (default train)")
    add_executor_arguments(p)
    p.add_argument("--shard-size", type=int, default=50, help="demos per shard file")
    p.add_argument(
        "--approach-bands",
        default="",
        help="approach band mix, e.g. top=1,oblique=1,horizontal=1 (default: none, "
        "the open episodes' grasps from above and place starts; docs/oracles.md)",
    )
    p.add_argument(
        "--episode-fn",
        default=None,
        help="module:function to run (default: the oracle episode)",
    )
    p.add_argument(
        "--rebuild-manifest",
        action="store_true",
        help="--out lost its manifest.json: rebuild it from the shards, then resume",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="JSON summary on the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from w2s_drake.datasets.demo_run import (
        DEFAULT_EPISODE_FN,
        DemoRunConfig,
        parse_band_mix,
        run_demos,
    )

    config = DemoRunConfig(
        task=args.task,
        episodes=args.episodes,
        seed=args.seed,
        split=args.split,
        out=args.out,
        shard_size=args.shard_size,
        executor=ExecutorConfig.from_arguments(args),
        episode_fn=args.episode_fn or DEFAULT_EPISODE_FN,
        approach_bands=parse_band_mix(args.approach_bands),
    )
    summary = run_demos(
        config, progress=not args.no_progress, rebuild=args.rebuild_manifest
    )
    for d in summary["dropped_shards"]:
        moved = f", moved to {d['moved_to']}" if d["moved_to"] else ""
        print(
            f"w2s demos: warning: {d['file']} was {d['problem']}{moved}; recorded "
            f"its episodes {d['indices']} again",
            file=sys.stderr,
        )
    for band, c in summary.get("per_band", {}).items():
        print(f"{band}: {c['succeeded']}/{c['attempted']} episodes succeeded")
    reasons = ", ".join(f"{k} {v}" for k, v in summary["failure_reasons"].items())
    print(
        f"{config.task}: {summary['succeeded']}/{summary['attempted']} episodes "
        f"succeeded ({100 * summary['success_rate']:.1f}%)"
        + (f"; failures: {reasons}" if reasons else "")
        + f"; ran {summary['ran']} in {summary['wall_s']:.1f} s "
        f"({summary['episodes_per_minute']:.1f} episodes/min); dataset: {config.out}"
    )
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    return 0
