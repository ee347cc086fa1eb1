"""Copy a trained affordance checkpoint into models/affordance/ with the record of how
it was made: the rollout commands, the training command, its time and machine, and
its measured figures on held-out rollouts.

Run: ``python scripts/tools/ship_affordance.py --checkpoint CKPT --eval EVAL
--name grasp_cpu [--note NOTE.md]``

Every figure in the written MODEL.md is read from files the repo's commands wrote:
the rollout datasets' run_config.yaml and manifest.json (``w2s rollouts``), the
checkpoint's config.yaml and metrics.json (``w2s train-affordance``) and the
evaluation's summary.json (``w2s eval-affordance``). The training state is not
shipped; ``AffordanceModel`` loads the shipped directory as it is.
"""

import argparse
import json
import os
import platform
import shutil
from pathlib import Path

from pydrake.common.yaml import yaml_load

from w2s_drake.cli.bench import cpu_model
from w2s_drake.fileio import atomic_write_text

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = (
    "config.yaml",
    "weights.safetensors",
    "best_weights.safetensors",
    "metrics.json",
    "curves.png",
)


def portable(text: str) -> str:
    """Repo-relative and ``~/...`` paths instead of this machine's directories."""
    return text.replace(f"{ROOT}/", "").replace(str(Path.home()), "~")


def ship_parser(doc: str) -> argparse.ArgumentParser:
    """The options of a ship script (this one, ship_baseline.py): --checkpoint,
    --name, --note; the script adds its own."""
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--checkpoint", required=True, type=Path)
    parser.add_argument("--name", required=True)
    parser.add_argument("--note", type=Path, default=None)
    return parser


def copy_checkpoint(ckpt: Path, out: Path) -> None:
    """Copies ``ckpt``'s SHIPPED files into ``out`` (created), the YAML and JSON
    made portable."""
    out.mkdir(parents=True, exist_ok=True)
    for name in SHIPPED:
        if name.endswith((".yaml", ".json")):
            atomic_write_text(out / name, portable((ckpt / name).read_text()))
        else:
            shutil.copyfile(ckpt / name, out / name)


def _rollouts_command(data: Path, scenes: int | None = None) -> tuple[str, dict]:
    """The command that records ``data`` (its first ``scenes`` scenes: a run that
    went on after training read it), and its manifest's counts."""
    run = yaml_load(filename=str(data / "run_config.yaml"))
    counts = json.loads((data / "manifest.json").read_text())["counts"]
    ex = run["executor"]
    envs = ",".join(map(str, run["env_types"]))
    command = (
        f"w2s rollouts --task {run['task']} --skill {run['skill']} "
        f"--scenes {scenes or run['scenes']} "
        f"--starts-per-scene {run['starts_per_scene']} "
        f"--away-per-scene {run['away_per_scene']} --env-types {envs} "
        f"--split {run['split']} --seed {run['seed']} --out {data} "
        f"--backend {ex['backend']} --workers {ex['workers']} --json"
    )
    return command, counts


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def write_record(ckpt: Path, ev: Path, out: Path, note: Path | None) -> str:
    cfg = yaml_load(filename=str(ckpt / "config.yaml"))
    metrics = json.loads((ckpt / "metrics.json").read_text())
    summary = json.loads((ev / "summary.json").read_text())
    datasets = [Path(d).expanduser() for d in cfg["data"] + cfg["val_data"]]
    datasets += [Path(d).expanduser() for d in summary["data"]]
    lines = [
        f"# {out.name}: the shipped {cfg['task']} affordance model "
        f"({cfg['network']['preset']} preset)",
        "",
        f"Written by `python scripts/tools/ship_affordance.py --checkpoint {ckpt} "
        f"--eval {ev} --name {out.name}" + (f" --note {note}" if note else "") + "`; "
        "every figure below comes from the files those commands wrote.",
        "",
        "## How it was made",
        "",
        "```bash",
    ]
    data_lines = []
    train = [Path(d).expanduser() for d in cfg["data"]]
    for d in dict.fromkeys(datasets):
        if d in train and len(train) == 1:
            # What training read (the run may have gone on since): metrics.json.
            command, _ = _rollouts_command(d, metrics["train_scenes"])
            data_lines.append(
                f"  - `{d}` (training): the first {metrics['train_scenes']} scenes, "
                f"{metrics['train_rollouts']} rollouts, {metrics['train_positives']} "
                "successes"
            )
        else:
            command, counts = _rollouts_command(d)
            data_lines.append(
                f"  - `{d}`: {counts['scenes']} scenes, {counts['rollouts']} "
                f"rollouts ({counts['simulated']} simulated), {counts['successes']} "
                f"successes ({_pct(counts['success_rate'])})"
            )
        lines.append(command)
    threads = cfg.get("num_threads", 0)
    lines += [
        f"w2s train-affordance --task {cfg['task']} --data {' '.join(cfg['data'])} "
        f"--val-data {' '.join(cfg['val_data'])} --out {ckpt} --preset "
        f"{cfg['network']['preset']} --epochs {cfg['epochs']} --seed {cfg['seed']} "
        f"--threads {threads} --json",
        f"w2s eval-affordance --checkpoint {ckpt} --data {' '.join(summary['data'])} "
        f"--out {ev} --json",
        "```",
        "",
        "- **Data** (train, validation, test):",
        *data_lines,
        f"- **Network:** {metrics['parameters']} parameters, variant "
        f"{metrics.get('variant', 'hetero-gatv2')}; BCE with positives weighted "
        f"{metrics['pos_weight']:.2f}, Adam at {cfg['lr']}, {cfg['batch_scenes']} "
        f"scenes per batch, seed {cfg['seed']}.",
        f"- **Training:** {metrics['epochs']} epochs in {metrics['train_s'] / 60:.1f} "
        f"min on {cpu_model() or platform.machine()} ({os.cpu_count()} cores), "
        f"{threads or 'all'} torch thread(s); best validation loss at epoch "
        f"{metrics['best']['epoch']} (`best_weights.safetensors`, what "
        "`AffordanceModel` loads); curves in `curves.png`.",
        "",
        "## Measured on the test rollouts",
        "",
        "| env type | rollouts | successes | AUROC | accuracy | top-scored start "
        "succeeds | mean start succeeds |",
        "|---|---|---|---|---|---|---|",
    ]
    rows = [("all", summary["overall"])] + list(summary["by_env_type"].items())
    for name, f in rows:
        lines.append(
            f"| {name} | {f['rollouts']} | {f['positives']} | {f['auroc']:.3f} | "
            f"{f['accuracy']:.3f} | {_pct(f['top_start_success'])} | "
            f"{_pct(f['mean_start_success'])} |"
        )
    lines += [
        "",
        "Test rollouts: scenes of test objects the model never saw in training or "
        "validation; the top-scored start is, per scene, the start among those "
        "recorded that the model ranks first (what choosing among sampled starts "
        "would get), against the mean success of the scene's starts. Reliability: "
        "`reliability.png`.",
    ]
    if note:
        lines += ["", "## Notes", "", note.read_text().strip()]
    return portable("\n".join(lines) + "\n")


def main() -> None:
    parser = ship_parser(__doc__)
    parser.add_argument("--eval", required=True, type=Path)
    args = parser.parse_args()
    ckpt, ev = args.checkpoint.expanduser(), args.eval.expanduser()
    out = ROOT / "models" / "affordance" / args.name
    copy_checkpoint(ckpt, out)
    atomic_write_text(
        out / "eval_summary.json", portable((ev / "summary.json").read_text())
    )
    shutil.copyfile(ev / "reliability.png", out / "reliability.png")
    atomic_write_text(out / "MODEL.md", write_record(ckpt, ev, out, args.note))
    print(f"shipped {out}")


if __name__ == "__main__":
    main()
