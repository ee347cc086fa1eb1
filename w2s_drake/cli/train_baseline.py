"""``w2s train-baseline``: train a baseline of the seed's comparison (§4.2).

    w2s train-baseline --method cvae --task grasp \
        --data ~/w2s_data/rollouts_grasp_train \
        --val-data ~/w2s_data/rollouts_grasp_val \
        --out out/baselines/cvae_grasp_cpu --preset cpu --epochs 150 --seed 0

``cvae``: the generative baseline, a conditional VAE over the rollouts' successful
starts (w2s_drake/baselines/cvae.py). Writes a checkpoint directory (config.yaml,
weights, best weights by validation negative ELBO, the training state, metrics.json,
curves.png) after every epoch; ``--resume`` continues one.

    w2s train-baseline --method bc2-ee --task grasp --data out/demos/bc2_grasp \
        --out out/baselines/bc2_ee_grasp_cpu --preset cpu --epochs 12 --seed 0

``bc2-ee`` / ``bc2-joint``: the BC2 baselines' policy (w2s_drake/baselines/
bc2_training.py), behaviour-cloned like the skills on BC2 demonstrations
(``w2s demos --task bc2``): the skills' checkpoint directory, with the joint-delta
head for bc2-joint. Exit status: 0 done, 2 bad input, 130 interrupted.
"""

import argparse
import json

METHODS = ("cvae", "bc2-ee", "bc2-joint")
PRESETS = ("cpu", "paper")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "train-baseline",
        help="train a baseline (cvae: the generative one; bc2-ee, bc2-joint: the BC2 "
        "policies; checkpoint directory)",
        description="Trains a baseline of the seed's comparison on w2s rollouts "
        "(cvae) or BC2 demonstrations (bc2-ee, bc2-joint).",
    )
    p.add_argument("--method", required=True, choices=METHODS)
    p.add_argument("--task", required=True, choices=("grasp", "place"))
    p.add_argument(
        "--data",
        required=True,
        nargs="+",
        help="rollout datasets (cvae) or BC2 demonstration datasets (bc2-*)",
    )
    p.add_argument("--val-data", nargs="*", default=[], help="validation datasets")
    p.add_argument("--out", required=True, help="checkpoint directory")
    p.add_argument("--preset", default="cpu", choices=PRESETS)
    p.add_argument(
        "--epochs", type=int, default=0, help="(0: cvae 150; bc2: the preset's)"
    )
    p.add_argument("--batch-scenes", type=int, default=8)
    p.add_argument(
        "--lr",
        type=float,
        default=0.0,
        help="Adam's learning rate (0: cvae 1e-3, bc2 the preset's 1e-4)",
    )
    p.add_argument("--beta", type=float, default=1.0, help="the KL weight")
    p.add_argument(
        "--prior", default="conditional", help="conditional (p(z | scene)) or standard"
    )
    p.add_argument(
        "--sa-init",
        default="models/affordance/grasp_cpu",
        help="affordance checkpoint whose SA stacks the CVAE starts from ('': random)",
    )
    p.add_argument(
        "--train-sa", action="store_true", help="train the SA stacks (default frozen)"
    )
    p.add_argument("--latent", type=int, default=0, help="latent size (0: preset's)")
    p.add_argument(
        "--max-scenes", type=int, default=0, help="first N scenes of each dataset"
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0, help="torch threads (0: auto)")
    p.add_argument("--device", default="cpu")
    p.add_argument("--resume", action="store_true", help="continue --out's run")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--json", action="store_true", help="JSON summary on the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.method != "cvae":
        return _bc2(args)
    import dataclasses as dc

    from w2s_drake.baselines.cvae_training import train_cvae, train_cvae_preset

    config = train_cvae_preset(
        args.preset,
        task=args.task,
        data=list(args.data),
        val_data=list(args.val_data),
        epochs=args.epochs or 150,
        batch_scenes=args.batch_scenes,
        lr=args.lr or 1e-3,
        beta=args.beta,
        max_scenes=args.max_scenes,
        sa_init=args.sa_init,
        freeze_sa=not args.train_sa,
        seed=args.seed,
        num_threads=args.threads,
        device=args.device,
    )
    network = {"prior": args.prior} | ({"latent": args.latent} if args.latent else {})
    config.network = dc.replace(config.network, **network)
    metrics = train_cvae(
        config, args.out, resume=args.resume, progress=not args.no_progress
    )
    best = metrics["best_row"]
    coverage = (
        f", val coverage {best['val_coverage_rad']:.3f} rad (scene-blind "
        f"{metrics['marginal_coverage_rad']:.3f})"
        if "val_coverage_rad" in best
        else ""
    )
    print(
        f"{config.task} cvae ({metrics['parameters']} params): {metrics['epochs']} "
        f"epochs on {metrics['train_starts']} successful starts of "
        f"{metrics['train_scenes']} scenes; best epoch {metrics['best']['epoch']} "
        f"({metrics['best']['key']} {metrics['best']['value']:.3f}){coverage}, "
        f"{metrics['train_s']:.0f} s; checkpoint: {args.out}"
    )
    if args.json:
        summary = {k: v for k, v in metrics.items() if k != "history"}
        print(json.dumps(summary, sort_keys=True))
    return 0


def _bc2(args: argparse.Namespace) -> int:
    from w2s_drake.baselines.bc2_training import bc2_preset, train_bc2

    overrides = {"epochs": args.epochs} if args.epochs else {}
    if args.lr:
        overrides["lr"] = args.lr
    config = bc2_preset(
        args.preset,
        args.method,
        task=args.task,
        data=list(args.data),
        val_data=list(args.val_data),
        seed=args.seed,
        num_threads=args.threads,
        device=args.device,
        **overrides,
    )
    metrics = train_bc2(
        config, args.out, resume=args.resume, progress=not args.no_progress
    )
    best = metrics["best"]
    print(
        f"{config.task} {args.method} ({metrics['parameters']} params): "
        f"{metrics['epochs']} epochs on {metrics['train_episodes']} demonstrations; "
        f"best epoch {best['epoch']} ({best['key']} {best['value']:.4f}), "
        f"{metrics['train_s']:.0f} s; checkpoint: {args.out}"
    )
    if args.json:
        summary = {k: v for k, v in metrics.items() if k != "history"}
        print(json.dumps(summary, sort_keys=True))
    return 0
