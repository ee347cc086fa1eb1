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
head for bc2-joint.

    w2s train-baseline --method bc-ee --task grasp --data out/demos/e2e_grasp \
        --out out/baselines/bc_ee_grasp_cpu --preset cpu --epochs 12 --seed 0

``bc-ee`` / ``bc-joint``: the end-to-end baselines' policy (w2s_drake/baselines/
e2e_training.py), the same behaviour cloning on end-to-end demonstrations
(``w2s demos --task e2e-grasp``). Exit status: 0 done, 2 bad input, 130
interrupted.
"""

import argparse

from w2s_drake.cli.training_options import (
    add_sample_cache_arguments,
    add_training_arguments,
    config_overrides,
    print_summary,
    sample_cache_options,
)

METHODS = ("cvae", "bc2-ee", "bc2-joint", "bc-ee", "bc-joint")
# The CVAE's defaults; the BC2 policies take their preset's.
CVAE_EPOCHS, CVAE_LR = 150, 1e-3


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "train-baseline",
        help="train a baseline (cvae: the generative one; bc2-ee, bc2-joint: the BC2 "
        "policies; bc-ee, bc-joint: the end-to-end ones; checkpoint directory)",
        description="Trains a baseline of the seed's comparison on w2s rollouts "
        "(cvae), BC2 demonstrations (bc2-ee, bc2-joint) or end-to-end "
        "demonstrations (bc-ee, bc-joint).",
    )
    p.add_argument("--method", required=True, choices=METHODS)
    add_training_arguments(
        p,
        data_help="rollout datasets (cvae), BC2 demonstration datasets (bc2-*) or "
        "end-to-end ones (bc-*)",
        epochs=None,
        lr=None,
        batch=("scenes", 8),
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
    # The behaviour-cloned policies' (bc2-*, bc-*); the CVAE prepares no samples.
    add_sample_cache_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.method != "cvae":
        return _bc2(args)
    import dataclasses as dc

    from w2s_drake.baselines.cvae_training import train_cvae, train_cvae_preset

    overrides = {"epochs": CVAE_EPOCHS, "lr": CVAE_LR} | config_overrides(args)
    config = train_cvae_preset(
        args.preset,
        beta=args.beta,
        max_scenes=args.max_scenes,
        sa_init=args.sa_init,
        freeze_sa=not args.train_sa,
        **overrides,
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
    line = (
        f"{config.task} cvae ({metrics['parameters']} params): {metrics['epochs']} "
        f"epochs on {metrics['train_starts']} successful starts of "
        f"{metrics['train_scenes']} scenes; best epoch {metrics['best']['epoch']} "
        f"({metrics['best']['key']} {metrics['best']['value']:.3f}){coverage}, "
        f"{metrics['train_s']:.0f} s; checkpoint: {args.out}"
    )
    print_summary(line, metrics, args, last=False)
    return 0


def _bc2(args: argparse.Namespace) -> int:
    """A BC2 (bc2-*) or end-to-end (bc-*) policy: the skills' behaviour cloning."""
    from w2s_drake.baselines.bc2_training import bc2_preset, train_bc2
    from w2s_drake.baselines.e2e_training import e2e_preset, train_e2e

    preset, train = bc2_preset, train_bc2
    if args.method.startswith("bc-"):
        preset, train = e2e_preset, train_e2e
    # The policy batches episodes, as the skills do (the preset's batch size).
    overrides = config_overrides(args)
    overrides.pop("batch_scenes", None)
    config = preset(args.preset, args.method, **overrides)
    metrics = train(
        config,
        args.out,
        resume=args.resume,
        progress=not args.no_progress,
        **sample_cache_options(args),
    )
    best = metrics["best"]
    line = (
        f"{config.task} {args.method} ({metrics['parameters']} params): "
        f"{metrics['epochs']} epochs on {metrics['train_episodes']} demonstrations; "
        f"best epoch {best['epoch']} ({best['key']} {best['value']:.4f}), "
        f"{metrics['train_s']:.0f} s; checkpoint: {args.out}"
    )
    print_summary(line, metrics, args, last=False)
    return 0
