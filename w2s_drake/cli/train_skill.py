"""``w2s train-skill``: behaviour-clone a grasp or place skill from demonstrations.

    w2s train-skill --task grasp --data out/demos/grasp --out out/skills/grasp_cpu \
        --preset cpu --epochs 30 --seed 0

Writes a checkpoint directory (docs/skills.md): config.yaml, normalisation.json,
weights, the training state, metrics.json and curves.png, after every epoch. Rerun
with ``--resume`` (and, if wanted, more ``--epochs``) to continue. Exit status: 0 done,
2 bad input, 130 interrupted (the last finished epoch is kept).
"""

import argparse
import json

from w2s_drake.cli.tasks import TASKS

# learning.policy_network.PRESET_NAMES (torch is imported only to train; a test
# keeps the two equal).
PRESET_NAMES = ("cpu", "paper")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "train-skill",
        help="train a behaviour-cloned skill policy (checkpoint directory)",
        description=(
            "Trains the PointNet++/LSTM skill policy on demo datasets (w2s demos) and "
            "writes a checkpoint directory to --out; --resume continues one."
        ),
    )
    p.add_argument("--task", required=True, choices=TASKS)
    p.add_argument("--data", required=True, nargs="+", help="demo dataset directories")
    p.add_argument("--out", required=True, help="checkpoint directory")
    p.add_argument("--preset", default="cpu", choices=PRESET_NAMES)
    p.add_argument("--epochs", type=int, default=None, help="default: the preset's")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--val-data",
        nargs="*",
        default=[],
        help="validation datasets (default: "
        "hold out --val-fraction of the training objects)",
    )
    p.add_argument("--val-fraction", type=float, default=0.1)
    p.add_argument("--batch-episodes", type=int, default=None)
    p.add_argument("--chunk-len", type=int, default=None)
    p.add_argument("--lr", type=float, default=None)
    p.add_argument("--threads", type=int, default=0, help="torch threads (0: auto)")
    p.add_argument("--device", default="cpu", help="torch device (cpu, cuda)")
    p.add_argument("--resume", action="store_true", help="continue --out's run")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--json", action="store_true", help="JSON summary on the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from w2s_drake.learning.bc_training import train_preset, train_skill

    overrides = {
        "task": args.task,
        "seed": args.seed,
        "data": list(args.data),
        "val_data": list(args.val_data),
        "val_fraction": args.val_fraction,
        "num_threads": args.threads,
        "device": args.device,
    }
    for name in ("epochs", "batch_episodes", "chunk_len", "lr"):
        if getattr(args, name) is not None:
            overrides[name] = getattr(args, name)
    config = train_preset(args.preset, **overrides)
    metrics = train_skill(
        config, args.out, resume=args.resume, progress=not args.no_progress
    )
    last = metrics["history"][-1]
    val = (
        f"val pose {last['val_pose_mm']:.2f} mm, "
        if "val_pose_mm" in last
        else "no validation, "
    )
    print(
        f"{config.task} ({config.network.preset}, {metrics['parameters']} params): "
        f"{metrics['epochs']} epochs on {metrics['train_episodes']} demos, "
        f"train pose {last['train_pose_mm']:.2f} mm, {val}"
        f"best epoch {metrics['best']['epoch']}, {metrics['train_s']:.0f} s; "
        f"checkpoint: {args.out}"
    )
    if args.json:
        summary = {k: v for k, v in metrics.items() if k != "history"}
        summary["last"] = last
        print(json.dumps(summary, sort_keys=True))
    return 0
