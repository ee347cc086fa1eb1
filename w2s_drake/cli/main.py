"""The ``w2s`` console script: one subcommand per module in w2s_drake.cli."""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import logging
import sys

from w2s_drake.fileio import one_line

# verb -> module; each module has register(subparsers) that adds its parser and sets
# ``func`` (called with the parsed args; returns the exit code).
VERBS = {
    "demo": "w2s_drake.cli.demo",
    "scene": "w2s_drake.cli.scene",
    "plan": "w2s_drake.cli.plan",
    "demos": "w2s_drake.cli.demos",
    "bench": "w2s_drake.cli.bench",
    "train-skill": "w2s_drake.cli.train_skill",
    "eval-skill": "w2s_drake.cli.eval_skill",
    "rollouts": "w2s_drake.cli.rollouts",
    "train-affordance": "w2s_drake.cli.train_affordance",
    "train-baseline": "w2s_drake.cli.train_baseline",
    "run": "w2s_drake.cli.run",
    "eval-affordance": "w2s_drake.cli.eval_affordance",
    "evaluate": "w2s_drake.cli.evaluate",
}


class UserError(Exception):
    """An error caused by the user's input; printed without a traceback."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="w2s", description="w2s_drake: where to start a skill in clutter."
    )
    subparsers = parser.add_subparsers(dest="verb", required=True)
    for module in VERBS.values():
        if importlib.util.find_spec(module) is None:
            continue  # a verb whose module is not installed in this checkout
        importlib.import_module(module).register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    # Drake's INFO lines (one per collision checker built, ...) drown the output.
    logging.getLogger("drake").setLevel(logging.WARNING)
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (UserError, ValueError, OSError) as e:
        # Bad input (or a file that cannot be read or written): a one-line message
        # naming what was wrong, no traceback.
        print(f"w2s {args.verb}: error: {one_line(e)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"w2s {args.verb}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
