"""``w2s train-affordance``: train the affordance model on rollout datasets.

    w2s train-affordance --task grasp --data ~/w2s_data/rollouts_grasp_train \
        --val-data ~/w2s_data/rollouts_grasp_val --out out/affordance/grasp_cpu \
        --preset cpu --epochs 30

Writes a checkpoint directory (config.yaml, weights, best weights by validation
loss, the training state, metrics.json, curves.png) after every epoch; ``--resume``
continues one. ``--graph``, ``--conv`` and ``--no-edge-features`` select the
ablations. Exit status: 0 done, 2 bad input, 130 interrupted.
"""

import argparse

from w2s_drake.cli.training_options import (
    add_training_arguments,
    config_overrides,
    print_summary,
)


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "train-affordance",
        help="train the affordance model (checkpoint directory)",
        description="Trains the affordance graph network on w2s rollouts datasets.",
    )
    add_training_arguments(
        p, data_help="rollout datasets", epochs=30, lr=1e-4, batch=("scenes", 8)
    )
    p.add_argument("--graph", default="hetero", help="hetero, homogeneous or none")
    p.add_argument("--conv", default="gatv2", help="gatv2 or gcn")
    p.add_argument("--no-edge-features", action="store_true")
    p.add_argument("--fraction", type=float, default=1.0, help="share of the data")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from w2s_drake.affordance.training import train_affordance, train_affordance_preset

    config = train_affordance_preset(
        args.preset,
        graph=args.graph,
        conv=args.conv,
        edge_features=not args.no_edge_features,
        fraction=args.fraction,
        **config_overrides(args),
    )
    metrics = train_affordance(
        config, args.out, resume=args.resume, progress=not args.no_progress
    )
    last = metrics["history"][-1]
    auroc = f", val AUROC {last['val_auroc']:.3f}" if "val_auroc" in last else ""
    line = (
        f"{config.task} affordance ({metrics['variant']}, {metrics['parameters']} "
        f"params): {metrics['epochs']} epochs on {metrics['train_rollouts']} rollouts "
        f"of {metrics['train_scenes']} scenes{auroc}, best epoch "
        f"{metrics['best']['epoch']}, {metrics['train_s']:.0f} s; "
        f"checkpoint: {args.out}"
    )
    print_summary(line, metrics, args)
    return 0
