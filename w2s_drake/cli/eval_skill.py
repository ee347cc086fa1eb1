"""``w2s eval-skill``: a learnt skill against the oracle on the same episodes.

    w2s eval-skill --task grasp --checkpoint models/skills/grasp_cpu \\
        --episodes 200 --split test --out out/eval/grasp --backend ray --workers 2
    w2s eval-skill --task grasp --checkpoint models/skills/grasp_cpu \\
        --target-mesh mug.stl --units mm --episodes 20 --out out/eval/mug

Runs the learnt skill from close-proximity starts in open scenes on objects of
``--split`` (test: never seen in training), or on your own mesh (``--target-mesh``;
``--container-mesh`` for the place task), and the oracle on the same episodes (each
episode in one worker, the oracle first, whose grasp verdicts the learnt skill's
episode reads back); prints both success rates. Rerun the same command to resume
(only the episodes and policies without a result run). The checkpoint is loaded and
checked before any episode runs. Episodes that ended in an error (not an outcome) are
left out of the rates and run again by a rerun. Exit status: 0 done, 1 some episodes
ended in errors, 2 bad input (a broken checkpoint included; nothing is recorded), 130
interrupted.
"""

from __future__ import annotations

import argparse
import json
import sys

from w2s_drake.cli.mesh_options import (
    add_mesh_arguments,
    apply_decomposition_timeout,
    describe,
    user_object,
)
from w2s_drake.cli.tasks import TASKS
from w2s_drake.executor import ExecutorConfig, add_executor_arguments


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "eval-skill",
        help="success rate of a learnt skill and of the oracle on the same episodes",
        description=__doc__.split("\n\n")[2].replace("\n", " "),
    )
    p.add_argument("--task", required=True, help=f"one of {', '.join(TASKS)}")
    p.add_argument("--checkpoint", required=True, help="learnt skill directory")
    p.add_argument("--weights", default="best", help="best (default) or last")
    p.add_argument("--episodes", type=int, default=200, help="episodes (default 200)")
    p.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    p.add_argument("--split", default="test", help="object split (default test)")
    p.add_argument("--out", required=True, help="results directory")
    p.add_argument("--no-oracle", action="store_true", help="learnt skill only")
    p.add_argument(
        "--gripper-logit-offset",
        type=float,
        default=None,
        help="lower the learnt skill's gripper logit by this (default: the "
        "checkpoint's gripper.json, else 0)",
    )
    add_mesh_arguments(p)
    p.add_argument(
        "--approach-band",
        default="",
        help="choose every episode's grasp (place: start) in this approach band "
        "(top, oblique, horizontal; all: the three in equal shares), report per band",
    )
    add_executor_arguments(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="JSON summary on the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from w2s_drake.evaluation.skill_evaluation import SkillEvalConfig, evaluate_skill

    apply_decomposition_timeout(args)
    target, container = user_object(args, "target"), user_object(args, "container")
    if container is not None and args.task != "place":
        raise ValueError("--container-mesh: only the place task has a container")
    for flag, obj in (("--target-mesh", target), ("--container-mesh", container)):
        if obj is not None:
            describe(obj.prepare(seed=args.seed, field=flag), flag)
    config = SkillEvalConfig(
        task=args.task,
        checkpoint=args.checkpoint,
        weights=args.weights,
        episodes=args.episodes,
        seed=args.seed,
        split=args.split,
        oracle=not args.no_oracle,
        gripper_logit_offset=args.gripper_logit_offset,
        out=args.out,
        executor=ExecutorConfig.from_arguments(args),
        target_object=target,
        container_object=container,
        approach_band=args.approach_band,
    )
    objects = f"{config.split} objects"
    if target is not None or container is not None:
        objects = " and ".join(o.path for o in (target, container) if o is not None)
    summary = evaluate_skill(config, progress=not args.no_progress)
    errors = 0
    for name in ("learnt", "oracle"):
        if name not in summary:
            continue
        s = summary[name]
        errors += s["errors"]
        if "succeeded" in s:
            reasons = ", ".join(f"{k} {v}" for k, v in s["failure_reasons"].items())
            print(
                f"{config.task} {name}: {s['succeeded']}/{s['episodes']} "
                f"({100 * s['success_rate']:.1f}%) on {objects}"
                + (f"; failures: {reasons}" if reasons else "")
            )
            for band, (ok, n) in s.get("per_band", {}).items():
                print(f"{config.task} {name} {band}: {ok}/{n}")
        if s["errors"]:
            print(
                f"{config.task} {name}: {s['errors']} episodes ended in an error, "
                "not counted (results.jsonl says why; rerun to run them again)",
                file=sys.stderr,
            )
    print(f"results: {config.out}")
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    return 1 if errors else 0
