"""Choose a skill's gripper logit offset from its validation sweep and write it.

Run: ``python scripts/tools/choose_gripper_offset.py --checkpoint SKILL EVAL...
[--dry-run] [--json]``, where each EVAL is a finished ``w2s eval-skill`` run of
SKILL's current weights on the validation split at one ``--gripper-logit-offset``
(docs/skills.md, "Gripper threshold").

The rule, fixed before looking at the results: the offset with the most successful
learnt episodes; among equals, the one whose neighbours in the sweep did best (a
peak, not an edge beside a drop), then the smaller offset. The chosen offset goes to
SKILL/gripper.json (atomically), unless ``--dry-run``. Refused, with the reason, when
an evaluation is of other weights, of the test split, unfinished, or of another
episode set than the others: the choice is made on validation episodes only.
"""

import argparse
import json
import sys
from pathlib import Path

from pydrake.common.yaml import yaml_load

from w2s_drake.evaluation.skill_evaluation import (
    CONFIG,
    SUMMARY,
    WEIGHTS_DIGEST,
    SkillEvalConfig,
    weights_digest,
)
from w2s_drake.learning.checkpoint import save_gripper_logit_offset


def read_sweep(checkpoint: Path, evals: list[Path]) -> list[dict]:
    """One row per evaluation: offset, succeeded, episodes; sorted by offset."""
    rows = []
    identity = None
    for d in evals:
        config_path, summary_path = d / CONFIG, d / SUMMARY
        if not config_path.is_file() or not summary_path.is_file():
            raise ValueError(f"{d}: not a finished w2s eval-skill run (no {SUMMARY})")
        config = yaml_load(filename=str(config_path))
        summary = json.loads(summary_path.read_text())
        if config.get("split") != "val":
            raise ValueError(
                f"{d}: split {config.get('split')!r}: choose on 'val' only"
            )
        current = weights_digest(
            SkillEvalConfig(
                task=config["task"],
                checkpoint=str(checkpoint),
                weights=config.get("weights", "best"),
            )
        )
        if (d / WEIGHTS_DIGEST).read_text().strip() != current:
            raise ValueError(f"{d}: results of other weights than {checkpoint}'s")
        key = (
            config["task"],
            config["seed"],
            config["episodes"],
            config.get("approach_band"),
        )
        if identity is not None and key != identity:
            raise ValueError(f"{d}: episodes {key} differ from the others' {identity}")
        identity = key
        learnt = summary["learnt"]
        if learnt["episodes"] != config["episodes"]:
            raise ValueError(
                f"{d}: {learnt['episodes']} of {config['episodes']} episodes"
            )
        rows.append(
            {
                "offset": float(config["gripper_logit_offset"]),
                "succeeded": int(learnt["succeeded"]),
                "episodes": int(learnt["episodes"]),
                "eval": str(d),
            }
        )
    offsets = [r["offset"] for r in rows]
    if len(set(offsets)) != len(offsets):
        raise ValueError(f"the sweep repeats an offset: {sorted(offsets)}")
    return sorted(rows, key=lambda r: r["offset"])


def choose(rows: list[dict]) -> dict:
    """The rule of the module docstring."""
    if not rows:
        raise ValueError("no evaluations given")

    def neighbours(i: int) -> int:
        return sum(rows[j]["succeeded"] for j in (i - 1, i + 1) if 0 <= j < len(rows))

    best = max(
        range(len(rows)),
        key=lambda i: (rows[i]["succeeded"], neighbours(i), -rows[i]["offset"]),
    )
    return rows[best]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--checkpoint", required=True, type=Path)
    p.add_argument("evals", nargs="+", type=Path)
    p.add_argument("--dry-run", action="store_true", help="print, write nothing")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    try:
        rows = read_sweep(args.checkpoint, args.evals)
        chosen = choose(rows)
    except (ValueError, KeyError, OSError) as e:
        print(f"choose_gripper_offset: {e}", file=sys.stderr)
        return 2
    if not args.dry_run:
        save_gripper_logit_offset(args.checkpoint, chosen["offset"])
    if args.json:
        print(json.dumps({"chosen": chosen["offset"], "sweep": rows}, indent=2))
    else:
        print("| offset | " + " | ".join(f"{r['offset']:g}" for r in rows) + " |")
        print("|---|" + "---|" * len(rows))
        print(
            f"| succeeded, of {rows[0]['episodes']} validation episodes | "
            + " | ".join(str(r["succeeded"]) for r in rows)
            + " |"
        )
        verb = "would write" if args.dry_run else "wrote"
        print(f"chosen {chosen['offset']:g}; {verb} {args.checkpoint / 'gripper.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
