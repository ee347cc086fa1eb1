"""``w2s scene``: generate, load, render, view and validate scenes.

Examples::

    w2s scene --env-type 5 --seed 3 --task grasp --out scene.yaml --render scene.png
    w2s scene --in scene.yaml --validate --json
    w2s scene --env-type 1 --seed 0 --target-mesh my_mug.obj --out mine.yaml
    w2s scene --prepare-library --split train
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

# scenes.spec.TASKS (the parser is built without Drake; a test keeps them equal).
TASKS = ("grasp", "place")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "scene",
        help="generate / render / validate a scene",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--env-type", type=int, default=3, help="environment type 1-6")
    p.add_argument("--seed", type=int, default=0, help="scene seed")
    p.add_argument("--task", default="grasp", choices=TASKS)
    p.add_argument("--in", dest="input", default="", help="load this scene YAML")
    p.add_argument("--out", default="", help="write the scene YAML here")
    p.add_argument("--render", default="", help="write a PNG of the scene here")
    p.add_argument("--render-robot", action="store_true", help="draw the Panda too")
    p.add_argument("--meshcat", action="store_true", help="show it in Meshcat")
    p.add_argument(
        "--validate",
        action="store_true",
        help="report interpenetration, robot overlap and unreachable targets",
    )
    p.add_argument(
        "--split",
        default="train",
        choices=("train", "val", "test"),
        help="library split",
    )
    p.add_argument(
        "--categories", default="", help="comma-separated library categories to use"
    )
    p.add_argument("--target-mesh", default="", help="your OBJ as the target")
    p.add_argument("--container-mesh", default="", help="your OBJ as the container")
    p.add_argument(
        "--obstacle-mesh", action="append", default=[], help="your OBJ as an obstacle"
    )
    p.add_argument("--max-attempts", type=int, default=25)
    p.add_argument(
        "--oracle",
        action="store_true",
        help="keep a scene only if the task's oracle completes it, no collision",
    )
    p.add_argument("--cache-dir", default="", help="decomposition cache directory")
    p.add_argument(
        "--prepare-library",
        action="store_true",
        help="decompose every library instance of --split now (warms the cache)",
    )
    p.add_argument("--json", action="store_true", help="JSON summary on the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from w2s_drake.scenes import scene_file
    from w2s_drake.scenes import spec as sp

    # Imports here keep `w2s --help` fast.
    from w2s_drake.scenes.decomposition import DecompositionConfig
    from w2s_drake.scenes.generator import GeneratorConfig, generate_scene

    decomposition = DecompositionConfig(cache_dir=args.cache_dir)
    if args.prepare_library:
        from w2s_drake.scenes.library import prepare_library

        only = [c for c in args.categories.split(",") if c]
        prepared = prepare_library(split=args.split, config=decomposition, only=only)
        for source, mesh in prepared.items():
            if mesh.fallback:
                print(f"fallback {source}: {mesh.fallback}")
        fallbacks = sum(bool(m.fallback) for m in prepared.values())
        print(
            f"prepared {len(prepared)} library instances in "
            f"{decomposition.cache_root()} ({fallbacks} with a fallback decomposition)"
        )
        return 0
    for flag, path in (("--out", args.out), ("--render", args.render)):
        if path and Path(path).is_dir():
            raise ValueError(f"{flag} {path!r}: is a directory, not a file")
    start = time.perf_counter()
    if args.input:
        scene = scene_file.load_scene(args.input)
    else:
        config = GeneratorConfig(
            max_attempts=args.max_attempts,
            split=args.split,
            categories=[c for c in args.categories.split(",") if c],
            target_mesh=args.target_mesh,
            container_mesh=args.container_mesh,
            obstacle_meshes=list(args.obstacle_mesh),
            decomposition=decomposition,
        )
        oracle = None
        if args.oracle:
            from w2s_drake.oracles.oracle_episode import scene_oracle

            oracle = scene_oracle(args.task)
        scene = generate_scene(
            env_type=args.env_type,
            seed=args.seed,
            task=args.task,
            config=config,
            oracle=oracle,
        )
    summary: dict[str, object] = dict(
        env_type=scene.env_type,
        seed=scene.seed,
        task=scene.task,
        target=scene.target.source or scene.target.name,
        obstacles=len(scene.obstacles),
        structure_parts=len(scene.structure),
        seconds=round(time.perf_counter() - start, 3),
    )
    if args.out:
        sp.save_scene(scene, args.out)
        summary["out"] = args.out
    if args.render:
        from w2s_drake.scenes.render import RenderConfig, save_render

        config = RenderConfig(robot=args.render_robot)
        save_render(scene, args.render, config=config, decomposition=decomposition)
        summary["render"] = args.render
    code = 0
    if args.validate:
        from w2s_drake.scenes.validation import validate_scene

        report = validate_scene(scene, decomposition=decomposition)
        summary["validation"] = report.to_dict()
        for line in report.problems():
            print(f"invalid: {line}", file=sys.stderr)
        code = 0 if report.ok else 1
    for key, value in summary.items():
        if key != "validation":
            print(f"{key:16s} {value}")
    if args.validate:
        print(f"{'valid':16s} {summary['validation']['ok']}")
    if args.meshcat:
        from w2s_drake.scenes.render import show_meshcat

        meshcat = show_meshcat(scene, decomposition=decomposition)
        print(f"meshcat: {meshcat.web_url()}  (press Enter to quit)")
        input()
    if args.json:
        print(json.dumps(summary, sort_keys=True))
    return code
