"""Copy a trained baseline checkpoint (``w2s train-baseline``) into models/baselines/
with the record of how it was made: the rollout commands of its data, the training
command, its time and machine, and its validation figures.

Run: ``python scripts/tools/ship_baseline.py --checkpoint CKPT --name cvae_grasp_cpu
[--out-label out/baselines/cvae_grasp_cpu] [--note NOTE.md]``

Every figure in the written MODEL.md is read from files the repo's commands wrote:
the rollout datasets' run_config.yaml and manifest.json (``w2s rollouts``) and the
checkpoint's config.yaml and metrics.json (``w2s train-baseline``). The training
state is not shipped; ``CVAEModel`` loads the shipped directory as it is.
"""

import json
import os
import platform
from pathlib import Path

from pydrake.common.yaml import yaml_load
from ship_affordance import _rollouts_command, copy_checkpoint, portable, ship_parser

from w2s_drake.cli.bench import cpu_model
from w2s_drake.fileio import atomic_write_text

ROOT = Path(__file__).resolve().parents[2]
EMPTY = "''"


def write_record(ckpt: Path, out: Path, out_label: str, note: Path | None) -> str:
    cfg = yaml_load(filename=str(ckpt / "config.yaml"))
    metrics = json.loads((ckpt / "metrics.json").read_text())
    net = cfg["network"]
    lines = [
        f"# {out.name}: the shipped {cfg['task']} generative baseline "
        f"({metrics['method']}, {net['preset']} preset)",
        "",
        f"Written by `python scripts/tools/ship_baseline.py --checkpoint {out_label} "
        f"--name {out.name}" + (" --note NOTE.md" if note else "") + "`; every "
        "figure below comes from the files those commands wrote.",
        "",
        "## How it was made",
        "",
        "```bash",
    ]
    for d in dict.fromkeys(Path(d).expanduser() for d in cfg["data"] + cfg["val_data"]):
        command, _ = _rollouts_command(d)
        lines.append(command)
    lines += [
        f"w2s train-baseline --method {metrics['method']} --task {cfg['task']} "
        f"--data {' '.join(cfg['data'])} --val-data {' '.join(cfg['val_data'])} "
        f"--out {out_label} --preset {net['preset']} --epochs {cfg['epochs']} "
        f"--seed {cfg['seed']} --lr {cfg['lr']} --beta {cfg['beta']} "
        f"--prior {net['prior']} --sa-init {cfg['sa_init'] or EMPTY}"
        + ("" if cfg["freeze_sa"] else " --train-sa")
        + f" --max-scenes {cfg['max_scenes']} --threads {cfg['num_threads']} --json",
        "```",
        "",
        f"- **Data:** the successful starts (success without collision, the "
        f"camera-away negatives excluded) of the scenes that have one: training "
        f"{metrics['train_starts']} starts of {metrics['train_scenes']} scenes, "
        f"validation {metrics['val_starts']} starts of {metrics['val_scenes']} scenes"
        + (
            f" (the first {cfg['max_scenes']} scenes of each dataset)"
            if cfg["max_scenes"]
            else ""
        )
        + ".",
        f"- **Network:** {metrics['parameters']} parameters; latent size "
        f"{net['latent']}, {net['prior']} prior, hidden width {net['hidden']}, scene "
        f"embedding 2 x {net['scene_width']}; SA stacks from `{cfg['sa_init']}`"
        + (" (frozen)" if cfg["freeze_sa"] else " (trained)")
        + f"; negative ELBO with KL weight {cfg['beta']}, Adam at {cfg['lr']}, "
        f"{cfg['batch_scenes']} scenes per batch, seed {cfg['seed']}.",
        f"- **Training:** {metrics['epochs']} epochs, {metrics['train_s'] / 60:.1f} "
        f"min of epoch time on {cpu_model() or platform.machine()} "
        f"({os.cpu_count()} cores, shared with a data job), "
        f"{cfg['num_threads'] or 'all'} torch thread(s); best validation negative "
        f"ELBO at epoch {metrics['best']['epoch']} (`best_weights.safetensors`, what "
        "`CVAEModel` loads); curves in `curves.png`.",
        "",
        "## Measured on the validation rollouts (best epoch)",
        "",
        "| figure | value |",
        "|---|---|",
    ]
    best = metrics["best_row"]
    k = cfg["coverage_samples"]
    rows = [
        ("negative ELBO (beta 1), nats per start", f"{best['val_nelbo']:.3f}"),
        (
            "  of which reconstruction NLL / KL",
            f"{best['val_nll']:.3f} / {best['val_kl']:.3f}",
        ),
        (
            f"coverage: mean distance from a val success to the nearest of {k} CVAE "
            "samples for its scene, rad",
            f"{best['val_coverage_rad']:.3f}",
        ),
        ("  median", f"{best['val_coverage_median_rad']:.3f}"),
        (
            f"reference: the same to the nearest of {k} training successes drawn "
            "scene-blind, rad",
            f"{metrics['marginal_coverage_rad']:.3f}",
        ),
    ]
    lines += [f"| {a} | {b} |" for a, b in rows]
    if note:
        lines += ["", "## Notes", "", note.read_text().strip()]
    return portable("\n".join(lines) + "\n")


def main() -> None:
    parser = ship_parser(__doc__)
    parser.add_argument(
        "--out-label", default="", help="how MODEL.md names --out (default: as is)"
    )
    args = parser.parse_args()
    ckpt = args.checkpoint.expanduser()
    out = ROOT / "models" / "baselines" / args.name
    copy_checkpoint(ckpt, out)
    label = args.out_label or str(ckpt)
    atomic_write_text(out / "MODEL.md", write_record(ckpt, out, label, args.note))
    print(f"shipped {out}")


if __name__ == "__main__":
    main()
