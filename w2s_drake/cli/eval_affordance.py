"""``w2s eval-affordance``: a trained affordance checkpoint on a held-out rollout
dataset (AUROC, accuracy, top-start success per env type, reliability plot)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "eval-affordance", help="an affordance checkpoint on held-out rollouts"
    )
    p.add_argument("--checkpoint", required=True, help="checkpoint directory")
    p.add_argument("--data", required=True, nargs="+", help="rollout datasets")
    p.add_argument("--out", required=True, help="directory for summary.json")
    p.add_argument("--weights", default="best", choices=("best", "last"))
    p.add_argument("--json", action="store_true", help="JSON summary on the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from w2s_drake.affordance.checkpoint_evaluation import evaluate_checkpoint

    summary = evaluate_checkpoint(
        Path(args.checkpoint), args.data, Path(args.out), weights=args.weights
    )
    o = summary["overall"]
    print(
        f"{o['rollouts']} rollouts ({o['positives']} successes) of {o['scenes']} "
        f"scenes: AUROC {o['auroc']:.3f}, accuracy {o['accuracy']:.3f}, top-scored "
        f"start succeeds {o['top_start_success']:.3f} (mean start "
        f"{o['mean_start_success']:.3f}); {args.out}/summary.json"
    )
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    return 0
