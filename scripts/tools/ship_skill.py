"""Copy a trained skill checkpoint into models/skills/ with the record of how it was
made: the commands, its data, its training time and machine, its measured success.

Run: ``python scripts/tools/ship_skill.py --checkpoint CKPT --data DEMOS [--eval EVAL
[--eval EVAL2 ...]] --name grasp_cpu``

The first ``--eval`` is the headline (open episodes, as every skill was measured):
its gripper logit offset ships with the weights. Further ones (the same weights
from one approach band, or from all in equal shares) get their own tables, per
band, and their summaries ship as ``eval_summary_<band>.json``.

Every figure in the written MODEL.md is read from the files the repo's commands
wrote: the checkpoint's config.yaml and metrics.json (``w2s train-skill``), the demo
dataset's manifest and run_config.yaml (``w2s demos``) and the evaluation's
config.yaml and summary.json (``w2s eval-skill``). The training state (Adam moments,
for --resume) is not shipped; the rest of the checkpoint is, so ``BCSkillPolicy``
loads the shipped directory as it is.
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
from w2s_drake.learning.checkpoint import (
    GRIPPER,
    gripper_logit_offset,
    save_gripper_logit_offset,
)

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = (
    "config.yaml",
    "normalisation.json",
    "weights.safetensors",
    "best_weights.safetensors",
    "metrics.json",
    "curves.png",
)
# Shipped when the checkpoint has them (a stale copy is removed otherwise).
OPTIONAL = ("start_domain.json",)


def portable(text: str) -> str:
    """``text`` with this checkout's root and the home directory written as repo-
    relative and ``~/...`` paths: shipped files name no machine's directories."""
    return text.replace(f"{ROOT}/", "").replace(str(Path.home()), "~")


def _copy_portable(src: Path, dst: Path) -> None:
    atomic_write_text(dst, portable(src.read_text()))


def _demos_command(run: dict) -> str:
    ex = run["executor"]
    fn = run.get("episode_fn", "")
    bands = run.get("approach_bands") or {}
    return (
        f"w2s demos --task {run['task']} --episodes {run['episodes']} "
        f"--split {run['split']} --seed {run['seed']} --out {run['out']}"
        + (f" --episode-fn {fn}" if fn else "")
        + (
            " --approach-bands "
            + ",".join(f"{k}={v:g}" for k, v in sorted(bands.items()))
            if bands
            else ""
        )
        + f" --backend {ex['backend']} --workers {ex['workers']} --json"
    )


def _eval_command(ecfg: dict) -> str:
    ex = ecfg["executor"]
    band = ecfg.get("approach_band") or ""
    return (
        f"w2s eval-skill --task {ecfg['task']} --checkpoint {ecfg['checkpoint']} "
        f"--episodes {ecfg['episodes']} --split {ecfg['split']} "
        f"--seed {ecfg['seed']}"
        + (f" --approach-band {band}" if band else "")
        + f" --out {ecfg['out']} --backend {ex['backend']} --workers {ex['workers']}"
        + ("" if ecfg["oracle"] else " --no-oracle")
        + (f" --weights {ecfg['weights']}" if ecfg["weights"] != "best" else "")
        + (
            f" --gripper-logit-offset {ecfg['gripper_logit_offset']:g}"
            if ecfg.get("gripper_logit_offset")
            else ""
        )
        + " --json"
    )


def _eval_table(ev: Path) -> list[str]:
    """The evaluation's success table (per band where it ran in bands)."""
    summary = json.loads((ev / "summary.json").read_text())
    lines = [
        "| policy | succeeded | success rate | per band | failures |",
        "|---|---|---|---|---|",
    ]
    for name in ("learnt", "oracle"):
        if name in summary:
            s = summary[name]
            reasons = ", ".join(f"{k} {v}" for k, v in s["failure_reasons"].items())
            bands = ", ".join(
                f"{b} {k} / {n}" for b, (k, n) in s.get("per_band", {}).items() if b
            )
            lines.append(
                f"| {name} | {s['succeeded']} / {s['episodes']} | "
                f"{100 * s['success_rate']:.1f} % | {bands or '-'} | "
                f"{reasons or '-'} |"
            )
    return lines


def _train_command(cfg: dict, out: str, threads: int) -> str:
    val = f" --val-data {' '.join(cfg['val_data'])}" if cfg["val_data"] else ""
    return (
        f"w2s train-skill --task {cfg['task']} --data {' '.join(cfg['data'])}{val} "
        f"--out {out} --preset {cfg['network']['preset']} --epochs {cfg['epochs']} "
        f"--seed {cfg['seed']} --threads {threads} --json"
    )


def check_evaluated(ckpt: Path, ev: Path) -> None:
    """Refuses an evaluation of other weights than the checkpoint's."""
    from w2s_drake.evaluation.skill_evaluation import SkillEvalConfig, weights_digest

    summary = json.loads((ev / "summary.json").read_text())
    ecfg = yaml_load(filename=str(ev / "config.yaml"))
    mine = weights_digest(
        SkillEvalConfig(
            task=ecfg["task"], checkpoint=str(ckpt), weights=ecfg["weights"]
        )
    )
    if summary.get("weights_sha256") != mine:
        raise SystemExit(
            f"{ev} evaluated weights {summary.get('weights_sha256')}, but {ckpt}'s "
            f"{ecfg['weights']} weights are {mine}: evaluate this checkpoint"
        )


def write_record(
    ckpt: Path,
    data: Path,
    evals: list[Path],
    out: Path,
    note: Path | None = None,
) -> str:
    ev = evals[0] if evals else None
    cfg = yaml_load(filename=str(ckpt / "config.yaml"))
    metrics = json.loads((ckpt / "metrics.json").read_text())
    manifest = json.loads((data / "manifest.json").read_text())
    run = yaml_load(filename=str(data / "run_config.yaml"))
    counts = manifest["counts"]
    last = metrics["history"][-1]
    best = metrics["best"]
    threads = cfg.get("num_threads", 0)
    train_min = metrics["train_s"] / 60
    cpu = cpu_model() or platform.machine()
    lines = [
        f"# {out.name}: the shipped {cfg['task']} skill ({cfg['network']['preset']} "
        "preset)",
        "",
        "Written by `python scripts/tools/ship_skill.py "
        f"--checkpoint {ckpt} --data {data}"
        + "".join(f" --eval {e}" for e in evals)
        + f" --name {out.name}"
        + (f" --note {note}" if note else "")
        + "`; every figure below comes from the files those "
        "commands wrote.",
        "",
        "## How it was made",
        "",
        "```bash",
        _demos_command(run),
        _train_command(cfg, str(ckpt), threads),
    ]
    for e in evals:
        lines.append(_eval_command(yaml_load(filename=str(e / "config.yaml"))))
    lines += [
        "```",
        "",
        f"- **Data:** {counts['succeeded']} demos (successful oracle episodes of "
        f"{counts['attempted']} attempted, {100 * counts['success_rate']:.1f} %) on "
        f"{run['split']} objects; {metrics['train_episodes']} demos, "
        f"{metrics['train_steps']} steps trained on; "
        f"{metrics['val_episodes']} validation demos "
        + (
            f"from {', '.join(cfg['val_data'])}."
            if cfg["val_data"]
            else "held out by object."
        ),
        f"- **Network:** {metrics['parameters']} parameters, "
        f"{cfg['network']['num_points']} points; Adam at {cfg['lr']}, "
        f"{cfg['batch_episodes']} episodes x {cfg['chunk_len']}-step chunks, seed "
        f"{cfg['seed']}.",
        f"- **Training:** {metrics['epochs']} epochs in {train_min:.1f} min "
        f"(+ {metrics['prepare_s']:.0f} s sampling) on {cpu} "
        f"({os.cpu_count()} cores), "
        f"{'all' if not threads else threads} torch thread(s), CPU only; "
        f"{last['train_samples_per_s']:.0f} samples/s in the last epoch.",
        f"- **Weights:** `best_weights.safetensors` (lowest validation loss, epoch "
        f"{best['epoch']}; `BCSkillPolicy` loads these) and `weights.safetensors` "
        f"(epoch {metrics['epochs']}). Last epoch: validation pose error "
        f"{last.get('val_pose_mm', float('nan')):.2f} mm (train "
        f"{last['train_pose_mm']:.2f} mm); curves in `curves.png`.",
    ]
    offset = gripper_logit_offset(out)
    if offset:
        lines.append(
            f"- **Gripper:** `{GRIPPER}` lowers the gripper logit by {offset:g} "
            "before the skill execution's threshold of 0, so the skill closes "
            "later than at the weighted BCE's even odds (docs/skills.md, "
            '"Gripper threshold").'
        )
    if ev is None:
        lines += [
            "",
            "## Measured success",
            "",
            "Not measured yet for these weights: `w2s eval-skill` (docs/skills.md) "
            "on the test objects, then this script again with `--eval`.",
        ]
    else:
        summary = json.loads((ev / "summary.json").read_text())
        lines += ["", "## Measured success", ""]
        lines += _eval_table(ev)
        lines += [
            "",
            f"On {summary['split']} objects"
            + (
                " (never in training or validation)"
                if summary["split"] == "test"
                else ""
            )
            + ", "
            "close-proximity starts in open scenes, the learnt skill and the oracle "
            "on the same episodes (`eval_summary.json`, per category in "
            "`success_by_category.png`).",
        ]
        for e in evals[1:]:
            band = yaml_load(filename=str(e / "config.yaml")).get("approach_band")
            lines += [
                "",
                f"The same weights from approach band **{band}** "
                + ("(the three bands in equal shares) " if band == "all" else "")
                + f"(`eval_summary_{band}.json`):",
                "",
            ]
            lines += _eval_table(e)
    if note:
        lines += ["", "## Notes", "", note.read_text().strip()]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", required=True, type=Path)
    parser.add_argument("--data", required=True, type=Path, help="its demo dataset")
    parser.add_argument(
        "--eval",
        type=Path,
        action="append",
        default=[],
        help="w2s eval-skill --out (repeatable; the first is the headline)",
    )
    parser.add_argument("--name", required=True, help="e.g. grasp_cpu")
    parser.add_argument(
        "--note", type=Path, default=None, help="markdown file: MODEL.md's Notes"
    )
    args = parser.parse_args()
    for e in args.eval:
        check_evaluated(args.checkpoint, e)
    bands = [
        yaml_load(filename=str(e / "config.yaml")).get("approach_band")
        for e in args.eval
    ]
    if any(not b for b in bands[1:]) or len(set(bands[1:])) < len(bands[1:]):
        raise SystemExit(
            "every --eval after the first must name its own --approach-band"
        )
    out = ROOT / "models" / "skills" / args.name
    out.mkdir(parents=True, exist_ok=True)
    for name in SHIPPED:
        if name.endswith((".yaml", ".json")):
            _copy_portable(args.checkpoint / name, out / name)
        else:
            shutil.copy2(args.checkpoint / name, out / name)
    for name in OPTIONAL:
        if (args.checkpoint / name).is_file():
            _copy_portable(args.checkpoint / name, out / name)
        else:
            (out / name).unlink(missing_ok=True)
    # The gripper logit offset the evaluation ran with ships with the weights, so
    # the shipped skill acts as measured (none evaluated: the checkpoint's own).
    offset = None
    if args.eval:
        ecfg = yaml_load(filename=str(args.eval[0] / "config.yaml"))
        offset = ecfg.get("gripper_logit_offset")
    if offset is None:
        offset = gripper_logit_offset(args.checkpoint)
    (out / GRIPPER).unlink(missing_ok=True)
    if offset:
        save_gripper_logit_offset(out, offset)
    for old in out.glob("eval_summary_*.json"):
        old.unlink()
    if args.eval:
        _copy_portable(args.eval[0] / "summary.json", out / "eval_summary.json")
        shutil.copy2(
            args.eval[0] / "success_by_category.png", out / "success_by_category.png"
        )
    for e, band in zip(args.eval[1:], bands[1:], strict=True):
        _copy_portable(e / "summary.json", out / f"eval_summary_{band}.json")
    record = write_record(args.checkpoint, args.data, args.eval, out, args.note)
    atomic_write_text(out / "MODEL.md", portable(record))
    print(f"shipped {args.checkpoint} -> {out}")


if __name__ == "__main__":
    main()
