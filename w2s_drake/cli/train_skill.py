"""``w2s train-skill``: behaviour-clone a grasp or place skill from demonstrations.

    w2s train-skill --task grasp --data out/demos/grasp --out out/skills/grasp_cpu \
        --preset cpu --epochs 30 --seed 0

Writes a checkpoint directory (docs/skills.md): config.yaml, normalisation.json,
weights, the training state, metrics.json and curves.png, after every epoch. Rerun
with ``--resume`` (and, if wanted, more ``--epochs``) to continue. Exit status: 0 done,
2 bad input, 130 interrupted (the last finished epoch is kept).
"""

import argparse

from w2s_drake.cli.training_options import (
    add_sample_cache_arguments,
    add_training_arguments,
    config_overrides,
    print_summary,
    sample_cache_options,
)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "train-skill",
        help="train a behaviour-cloned skill policy (checkpoint directory)",
        description=(
            "Trains the PointNet++/LSTM skill policy on demo datasets (w2s demos) and "
            "writes a checkpoint directory to --out; --resume continues one."
        ),
    )
    add_training_arguments(
        p,
        data_help="demo dataset directories",
        epochs=None,
        lr=None,
        batch=("episodes", None),
        val_help="validation datasets (default: "
        "hold out --val-fraction of the training objects)",
    )
    p.add_argument("--val-fraction", type=float, default=0.1)
    p.add_argument("--chunk-len", type=int, default=None)
    add_sample_cache_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from w2s_drake.learning.bc_training import train_preset, train_skill

    overrides = config_overrides(args) | {"val_fraction": args.val_fraction}
    if args.chunk_len is not None:
        overrides["chunk_len"] = args.chunk_len
    config = train_preset(args.preset, **overrides)
    metrics = train_skill(
        config,
        args.out,
        resume=args.resume,
        progress=not args.no_progress,
        **sample_cache_options(args),
    )
    last = metrics["history"][-1]
    val = (
        f"val pose {last['val_pose_mm']:.2f} mm, "
        if "val_pose_mm" in last
        else "no validation, "
    )
    line = (
        f"{config.task} ({config.network.preset}, {metrics['parameters']} params): "
        f"{metrics['epochs']} epochs on {metrics['train_episodes']} demos, "
        f"train pose {last['train_pose_mm']:.2f} mm, {val}"
        f"best epoch {metrics['best']['epoch']}, {metrics['train_s']:.0f} s; "
        f"checkpoint: {args.out}"
    )
    print_summary(line, metrics, args)
    return 0
