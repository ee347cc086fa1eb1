"""The options and the summary shared by the training verbs (``w2s train-skill``,
``w2s train-affordance``, ``w2s train-baseline``)::

    --task grasp|place --data DIR... [--val-data DIR...] --out DIR
    [--preset cpu|paper] [--epochs N] [--lr LR] [--batch-scenes N | --batch-episodes
    N] [--seed S] [--threads N]
    [--device cpu|cuda] [--resume] [--no-progress] [--json]

Parsing stays free of torch (``w2s --help`` is fast); each verb adds its own options
and builds its config from ``config_overrides`` and them.
"""

import argparse
import json

from w2s_drake.cli.tasks import TASKS

# The network presets: learning.policy_network.PRESET_NAMES, copied so that the
# parser imports no torch (tests/test_cli_startup.py keeps the two equal); the
# affordance and CVAE presets are the same names.
PRESET_NAMES = ("cpu", "paper")


def add_training_arguments(
    p: argparse.ArgumentParser,
    *,
    data_help: str,
    epochs: int | None,
    lr: float | None,
    batch: tuple[str, int | None],
    val_help: str = "validation datasets",
) -> None:
    """Adds the shared options; ``epochs`` / ``lr`` are their defaults (None: the
    preset's), ``batch`` the batch option's unit and default (``("scenes", 8)``:
    ``--batch-scenes``, 8 by default)."""
    p.add_argument("--task", required=True, choices=TASKS)
    p.add_argument("--data", required=True, nargs="+", help=data_help)
    p.add_argument("--val-data", nargs="*", default=[], help=val_help)
    p.add_argument("--out", required=True, help="checkpoint directory")
    p.add_argument("--preset", default="cpu", choices=PRESET_NAMES)
    p.add_argument(
        "--epochs",
        type=int,
        default=epochs,
        help=None if epochs is not None else "default: the preset's",
    )
    p.add_argument("--lr", type=float, default=lr, help="Adam's learning rate")
    unit, size = batch
    p.add_argument(f"--batch-{unit}", type=int, default=size, help=f"{unit} per batch")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0, help="torch threads (0: auto)")
    p.add_argument("--device", default="cpu", help="torch device (cpu, cuda)")
    p.add_argument("--resume", action="store_true", help="continue --out's run")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--json", action="store_true", help="JSON summary on the last line")


def add_sample_cache_arguments(p: argparse.ArgumentParser) -> None:
    """--sample-cache DIR, --no-sample-cache and --prepare-workers N: where the
    prepared behaviour-cloning samples are cached (learning/sample_cache.py) and how
    many processes prepare those it lacks; read back by ``sample_cache_options``."""
    p.add_argument(
        "--sample-cache",
        default="",
        metavar="DIR",
        help="cache of prepared samples (default: $W2S_DRAKE_SAMPLE_CACHE, else "
        "$W2S_DRAKE_CACHE/samples, else ~/.cache/w2s_drake/samples)",
    )
    p.add_argument(
        "--no-sample-cache",
        action="store_true",
        help="prepare every sample, read and write no cache",
    )
    p.add_argument(
        "--prepare-workers",
        type=int,
        default=1,
        help="processes preparing the samples the cache lacks",
    )


def sample_cache_options(args: argparse.Namespace) -> dict:
    """train_skill's ``sample_cache`` and ``prepare_workers`` from the options."""
    return {
        "sample_cache": None if args.no_sample_cache else args.sample_cache,
        "prepare_workers": args.prepare_workers,
    }


def config_overrides(args: argparse.Namespace) -> dict:
    """The training config's fields the shared options set (``epochs``, ``lr`` and
    the batch size only where given)."""
    out = {
        "task": args.task,
        "data": list(args.data),
        "val_data": list(args.val_data),
        "seed": args.seed,
        "num_threads": args.threads,
        "device": args.device,
    }
    names = ("epochs", "lr", "batch_scenes", "batch_episodes")
    for name in names:
        if getattr(args, name, None) is not None:
            out[name] = getattr(args, name)
    return out


def print_summary(
    line: str, metrics: dict, args: argparse.Namespace, *, last: bool = True
) -> None:
    """Prints ``line``, then with ``--json`` metrics.json without its history (and
    with its ``last`` epoch's row) as one JSON line."""
    print(line)
    if args.json:
        summary = {k: v for k, v in metrics.items() if k != "history"}
        if last:
            summary["last"] = metrics["history"][-1]
        print(json.dumps(summary, sort_keys=True))
