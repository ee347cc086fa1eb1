"""``w2s rollouts``: roll the learnt skill out from sampled starts in oracle-validated
cluttered scenes, into a resumable affordance dataset.

    w2s rollouts --task grasp --skill models/skills/grasp_cpu --scenes 600 \
        --starts-per-scene 10 --env-types 1-6 --split train --out ~/w2s_data/ro \
        --backend ray --workers 2 --json
    w2s rollouts --task place --skill models/skills/place_cpu --scenes 60 \
        --env-types 1-6 --split train --out ~/w2s_data/ro_place --json

Place scenes are kept where the place oracle's check carries the held object in;
the held object is then in the hand at that check's grasp at every start
(docs/affordance.md, "Place rollouts").

Rerun the same command to resume. Exit status: 0 done, 1 done with scene errors
(not recorded; a rerun tries them again), 2 bad input, 130 interrupted.
"""

from __future__ import annotations

import argparse
import json

from w2s_drake.executor import add_executor_arguments


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "rollouts",
        help="affordance rollouts of a learnt skill (resumable dataset)",
        description=(
            "Generates --scenes oracle-validated scenes evenly over --env-types, "
            "observes each, samples --starts-per-scene starts (plus "
            "--away-per-scene camera-away negatives) and rolls the skill out from "
            "each; docs/datasets.md describes the dataset."
        ),
    )
    p.add_argument("--task", required=True, help="grasp or place")
    p.add_argument("--skill", required=True, help="the skill's checkpoint directory")
    p.add_argument("--scenes", required=True, type=int, help="scenes (work items)")
    p.add_argument(
        "--starts-per-scene", type=int, default=20, help="simulated (default 20)"
    )
    p.add_argument(
        "--away-per-scene", type=int, default=4, help="camera-away (default 4)"
    )
    p.add_argument("--env-types", default="1-6", help="e.g. 1-6 or 1,3,5")
    p.add_argument("--split", default="train", help="object split (default train)")
    p.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    p.add_argument("--out", required=True, help="dataset directory")
    add_executor_arguments(p)
    p.add_argument(
        "--worker-fn",
        default="w2s_drake.affordance.rollouts:rollout_scene_outcome",
        help="module:function rolling out one scene",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="JSON summary on the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from w2s_drake.affordance.rollout_run import (
        RolloutRunConfig,
        parse_env_types,
        run_rollouts,
    )
    from w2s_drake.executor import ExecutorConfig

    config = RolloutRunConfig(
        task=args.task,
        skill=args.skill,
        scenes=args.scenes,
        starts_per_scene=args.starts_per_scene,
        away_per_scene=args.away_per_scene,
        env_types=parse_env_types(args.env_types),
        split=args.split,
        seed=args.seed,
        out=args.out,
        executor=ExecutorConfig.from_arguments(args),
        worker_fn=args.worker_fn,
    )
    summary = run_rollouts(config, progress=not args.no_progress)
    by_env = ", ".join(
        f"env {k}: {v.get('successes', 0)}/"
        f"{v.get('rollouts', 0) - v.get('negatives_away', 0)}"
        for k, v in summary["by_env_type"].items()
    )
    print(
        f"{config.task} rollouts: {summary['scenes']} scenes, {summary['simulated']} "
        f"simulated ({100 * summary['success_rate']:.1f} % succeeded; {by_env}), "
        f"{summary['failed_scenes']} scenes without rollouts, "
        f"{len(summary['errors'])} errors; ran {summary['ran']} scenes in "
        f"{summary['wall_s']:.0f} s ({summary['rollouts_per_minute']:.1f} rollouts/min)"
    )
    for index, error in sorted(summary["errors"].items()):
        print(f"  scene {index}: {error}")
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    return 1 if summary["errors"] else 0
