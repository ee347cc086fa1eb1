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
import json

PRESETS = ("cpu", "paper")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "train-affordance",
        help="train the affordance model (checkpoint directory)",
        description="Trains the affordance graph network on w2s rollouts datasets.",
    )
    p.add_argument("--task", required=True, choices=("grasp", "place"))
    p.add_argument("--data", required=True, nargs="+", help="rollout datasets")
    p.add_argument("--val-data", nargs="*", default=[], help="validation datasets")
    p.add_argument("--out", required=True, help="checkpoint directory")
    p.add_argument("--preset", default="cpu", choices=PRESETS)
    p.add_argument("--graph", default="hetero", help="hetero, homogeneous or none")
    p.add_argument("--conv", default="gatv2", help="gatv2 or gcn")
    p.add_argument("--no-edge-features", action="store_true")
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--batch-scenes", type=int, default=8)
    p.add_argument("--lr", type=float, default=1e-4, help="Adam's learning rate")
    p.add_argument("--fraction", type=float, default=1.0, help="share of the data")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0, help="torch threads (0: auto)")
    p.add_argument("--device", default="cpu")
    p.add_argument("--resume", action="store_true", help="continue --out's run")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--json", action="store_true", help="JSON summary on the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from w2s_drake.affordance.training import train_affordance, train_affordance_preset

    config = train_affordance_preset(
        args.preset,
        graph=args.graph,
        conv=args.conv,
        edge_features=not args.no_edge_features,
        task=args.task,
        data=list(args.data),
        val_data=list(args.val_data),
        epochs=args.epochs,
        batch_scenes=args.batch_scenes,
        lr=args.lr,
        fraction=args.fraction,
        seed=args.seed,
        num_threads=args.threads,
        device=args.device,
    )
    metrics = train_affordance(
        config, args.out, resume=args.resume, progress=not args.no_progress
    )
    last = metrics["history"][-1]
    auroc = f", val AUROC {last['val_auroc']:.3f}" if "val_auroc" in last else ""
    print(
        f"{config.task} affordance ({metrics['variant']}, {metrics['parameters']} "
        f"params): {metrics['epochs']} epochs on {metrics['train_rollouts']} rollouts "
        f"of {metrics['train_scenes']} scenes{auroc}, best epoch "
        f"{metrics['best']['epoch']}, {metrics['train_s']:.0f} s; "
        f"checkpoint: {args.out}"
    )
    if args.json:
        summary = {k: v for k, v in metrics.items() if k != "history"}
        summary["last"] = last
        print(json.dumps(summary, sort_keys=True))
    return 0
