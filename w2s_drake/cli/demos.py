"""``w2s demos``: record expert demonstrations into a resumable HDF5 dataset.

    w2s demos --task grasp --episodes 200 --out out/demos/grasp --workers 2 \
        --backend ray --json

Runs ``--episodes`` oracle episodes (indices 0..N-1, seeded from ``--seed``); the
successful ones become demos. Running the same command again after an interruption
resumes the run; a shard found truncated or corrupt on resume is moved aside (said
on stderr) and its episodes recorded again.

    w2s demos --task bc2 --rollouts out/rollouts/grasp_train --episodes 500 \
        --out out/demos/bc2_grasp

records BC2 demonstrations instead (docs/baselines.md): episode i is the planner's
path from the initial configuration to the i-th successful start of the rollouts
(the task is theirs), executed in the station; --episodes defaults to all of them.

    w2s demos --task e2e-grasp --env-types 1-6 --episodes 1000 \
        --out out/demos/e2e_grasp

records end-to-end demonstrations (docs/baselines.md): episode i generates an
oracle-validated cluttered scene of env type i mod the env types and demonstrates
the whole episode there: the planner's path from the initial configuration to the
oracle's start, then the oracle's grasp.

A directory with shards but no manifest.json is refused; ``--rebuild-manifest``
makes one from the shards, then resumes. Exit status: 0 done, 2 bad input, 130
interrupted.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from w2s_drake.cli.tasks import TASKS
from w2s_drake.executor import ExecutorConfig, add_executor_arguments

# The end-to-end demonstration tasks: "e2e-" and the skill's task (grasp only so
# far: the place pipeline waits for issue 21).
E2E_TASKS = ("e2e-grasp",)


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
    p.add_argument(
        "--task",
        required=True,
        help=f"one of {', '.join(TASKS)}, bc2 (reaching the starts of --rollouts) "
        f"or {', '.join(E2E_TASKS)} (whole episodes in generated clutter)",
    )
    p.add_argument(
        "--episodes",
        type=int,
        default=None,
        help="episodes attempted (required, except for bc2: default all the starts)",
    )
    p.add_argument(
        "--rollouts",
        default="",
        help="bc2: the rollout dataset whose successful starts are demonstrated",
    )
    p.add_argument(
        "--rollout-scenes",
        type=int,
        default=0,
        help="bc2: use its first N scenes (default 0: all of a finished dataset)",
    )
    p.add_argument(
        "--env-types",
        default="1-6",
        help="e2e-*: the env types of the scenes, episode i's the i-th mod their "
        "number (default 1-6)",
    )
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
        BC2_EPISODE_FN,
        DEFAULT_EPISODE_FN,
        E2E_EPISODE_FN,
        DemoRunConfig,
        parse_band_mix,
        rollout_starts,
        run_demos,
    )
    from w2s_drake.datasets.rollout_dataset import RolloutDataset

    task, episodes, episode_fn = args.task, args.episodes, DEFAULT_EPISODE_FN
    env_types = []
    if task == "e2e-place":
        raise ValueError(
            "--task e2e-place: end-to-end place demonstrations wait for the place "
            "pipeline (issue 21); only e2e-grasp so far"
        )
    if task in E2E_TASKS:
        from w2s_drake.affordance.rollout_run import parse_env_types

        task, episode_fn = task.removeprefix("e2e-"), E2E_EPISODE_FN
        env_types = parse_env_types(args.env_types)
    if (task == "bc2") != bool(args.rollouts):
        raise ValueError("--task bc2 and --rollouts go together")
    if task == "bc2":
        task, episode_fn = RolloutDataset(Path(args.rollouts)).task, BC2_EPISODE_FN
        if episodes is None:
            episodes = len(
                rollout_starts(args.rollouts, task=task, max_scenes=args.rollout_scenes)
            )
    if episodes is None:
        raise ValueError("--episodes: required (except with --task bc2)")
    config = DemoRunConfig(
        task=task,
        env_types=env_types,
        episodes=episodes,
        rollouts=args.rollouts,
        rollout_scenes=args.rollout_scenes,
        seed=args.seed,
        split=args.split,
        out=args.out,
        shard_size=args.shard_size,
        executor=ExecutorConfig.from_arguments(args),
        episode_fn=args.episode_fn or episode_fn,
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
    kind = "e2e-" if env_types else ""
    print(
        f"{kind}{config.task}: {summary['succeeded']}/{summary['attempted']} episodes "
        f"succeeded ({100 * summary['success_rate']:.1f}%)"
        + (f"; failures: {reasons}" if reasons else "")
        + f"; ran {summary['ran']} in {summary['wall_s']:.1f} s "
        f"({summary['episodes_per_minute']:.1f} episodes/min); dataset: {config.out}"
    )
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    return 0
