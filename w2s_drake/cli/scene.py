"""``w2s scene``: generate, load, render, view and validate scenes.

Examples::

    w2s scene --env-type 5 --seed 3 --task grasp --out scene.yaml --render scene.png
    w2s scene --in scene.yaml --validate --json
    w2s scene --env-type 1 --seed 0 --target-mesh my_mug.obj --out mine.yaml
    w2s scene --env-type 1 --target-mesh mug.stl --units mm --target-pose stable
    w2s scene --prepare-library --split train
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
import time
from pathlib import Path

from w2s_drake.cli.mesh_options import (
    add_mesh_arguments,
    apply_decomposition_timeout,
    describe,
    user_object,
)
from w2s_drake.cli.tasks import TASKS
from w2s_drake.fileio import one_line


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
    add_mesh_arguments(p)
    p.add_argument(
        "--obstacle-mesh",
        action="append",
        default=[],
        metavar="FILE",
        help="your own mesh as an obstacle (repeatable; --units apply)",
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
    p.add_argument(
        "--verbose",
        action="store_true",
        help="print each rejected attempt and a count of the rejection reasons",
    )
    p.add_argument("--json", action="store_true", help="JSON summary on the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # A thin wrapper over the public API (w2s_drake/api.py), imported here to keep
    # `w2s --help` fast.
    from w2s_drake import api

    apply_decomposition_timeout(args)
    decomposition = api.DecompositionConfig(cache_dir=args.cache_dir)
    if args.prepare_library:
        from w2s_drake.scenes.library import prepare_library

        only = [c for c in args.categories.split(",") if c]
        prepared = prepare_library(split=args.split, config=decomposition, only=only)
        for source, mesh in prepared.items():
            if mesh.fallback:
                # A timeout's fallback is not cached: the next run decomposes again.
                again = " (not cached: a timeout's)" if mesh.provisional else ""
                print(f"fallback {source}: {mesh.fallback}{again}")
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
        scene = api.load_scene(args.input)
    else:
        meshes = _user_meshes(args, decomposition)
        config = api.GeneratorConfig(
            max_attempts=args.max_attempts,
            split=args.split,
            categories=[c for c in args.categories.split(",") if c],
            target_mesh=meshes["target"],
            container_mesh=meshes["container"],
            obstacle_meshes=meshes["obstacles"],
            decomposition=decomposition,
        )
        rejections: collections.Counter[str] = collections.Counter()
        try:
            scene = api.generate_scene(
                env_type=args.env_type,
                seed=args.seed,
                task=args.task,
                config=config,
                oracle=args.oracle,
                rejections=rejections,
                on_rejection=_say_rejected if args.verbose else None,
            )
        except api.OracleHookError as e:
            # A fault of the oracle, not of the scene: one line, no traceback.
            print(f"w2s scene: error: {one_line(e)}", file=sys.stderr)
            return 1
        finally:
            if args.verbose:
                _say_rejections(rejections)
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
        api.save_scene(scene, args.out)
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


def _say_rejected(attempt: int, reason: str) -> None:
    print(f"attempt {attempt}: rejected: {reason}", file=sys.stderr)


def _say_rejections(rejections: collections.Counter[str]) -> None:
    """The count of each rejection reason, most frequent first (stderr)."""
    total = sum(rejections.values())
    print(f"rejected attempts: {total}", file=sys.stderr)
    for reason, count in rejections.most_common():
        print(f"{count:6d}  {reason}", file=sys.stderr)


def _user_meshes(args: argparse.Namespace, decomposition) -> dict:
    """The user's meshes repaired, scaled and rested (scenes.user_object), as the
    files the generator places; prints what was done, and why a target the hand
    cannot grasp from above has no grasp."""
    from w2s_drake.api import UserObject

    out: dict = {"target": "", "container": "", "obstacles": []}
    for role in ("target", "container"):
        obj = user_object(args, role)
        if obj is None:
            continue
        flag = f"--{role}-mesh"
        prepared = obj.prepare(seed=args.seed, config=decomposition, field=flag)
        describe(prepared, flag)
        if role == "target" and args.task == "grasp":
            _say_if_ungraspable(prepared, flag, decomposition)
        out[role] = prepared.path
    for i, path in enumerate(args.obstacle_mesh):
        flag = f"--obstacle-mesh[{i}]"
        prepared = UserObject(path=path, units=args.units).prepare(
            seed=args.seed, config=decomposition, field=flag
        )
        describe(prepared, flag)
        out["obstacles"].append(prepared.path)
    return out


def _say_if_ungraspable(prepared, flag: str, decomposition) -> None:
    """Prints why the Panda hand has no grasp from above on the prepared target
    (the annotations are cached under the key the scene's oracle check uses)."""
    from w2s_drake.oracles import grasp_annotations as ga
    from w2s_drake.oracles.episode_setup import target_mesh
    from w2s_drake.scenes.mesh import mesh_hash

    mesh = target_mesh(prepared.scene_object(name="target"), decomposition)
    grasps = ga.load_or_sample_grasps(
        mesh=mesh,
        source=f"mesh_{mesh_hash(mesh)[:16]}",
        cache_root=decomposition.cache_root(),
    )
    support_z = float(mesh.bounds[0][2])
    above = [
        g
        for g in grasps
        if ga.usable_on_support(g.pose(), g.width, support_z, ga.FROM_ABOVE_RISE_DEG)
    ]
    print(f"{flag}: {len(grasps)} grasps, {len(above)} from above")
    if not above:
        why = ga.explain_no_grasp(mesh) or "none found on this pose"
        print(f"{flag}: warning: the Panda hand cannot grasp it from above: {why}")
