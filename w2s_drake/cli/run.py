"""``w2s run``: one deployed episode of the full pipeline (observe, choose where to
start, reach it, run the unchanged skill) in a cluttered scene.

    w2s run                        # grasp, env type 3, seed 0, the shipped models
    w2s run --env-type 6 --seed 2 --video out/run.mp4 --json
    w2s run --scene my_scene.yaml --method naive --privileged-geometry
    w2s run --meshcat               # watch (and replay) the episode in Meshcat
    w2s run --method cvae          # the generative baseline's start
    w2s run --method bc2-ee        # a BC2 policy reaches a start, then the skill
    w2s run --method bc-joint      # an end-to-end policy runs the whole episode
    w2s run --threads 2            # torch threads (default 1)
    w2s run --task place --method naive   # carry the held object into the container

Exit status: 0 the episode succeeded, 1 it failed (the reason is printed), 2 bad
input, 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from w2s_drake import shipped_path
from w2s_drake.cli.mesh_options import (
    add_mesh_arguments,
    apply_decomposition_timeout,
    describe,
    user_object,
)
from w2s_drake.fileio import atomic_write_text


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "run",
        help="one full pipeline episode in a cluttered scene (where to start + skill)",
        description=(
            "Observes the scene, chooses the start with the affordance model and the "
            "start-configuration program (or --method naive: the sampler's start; "
            "--method cvae: the generative baseline's; --method bc2-ee / bc2-joint: "
            "a BC2 policy reaches a start and hands over; --method bc-ee / "
            "bc-joint: an end-to-end policy runs the whole episode), "
            "plans the reach, runs the skill, and judges the episode "
            "(w2s_drake/pipeline/)."
        ),
    )
    p.add_argument(
        "--task",
        default="grasp",
        help="grasp (default) or place (methods affordance and naive; the held "
        "object in the hand at the grasp the place oracle's check validated)",
    )
    p.add_argument("--env-type", type=int, default=3, help="1-6 (default 3, a wall)")
    p.add_argument("--seed", type=int, default=0, help="scene and episode seed")
    p.add_argument("--split", default="test", help="object split (default test)")
    p.add_argument(
        "--scenario", default="", help="a scenario YAML (diagrams/) instead of flags"
    )
    p.add_argument("--scene", default="", help="a scene YAML instead of generating")
    # Your own target mesh in a generated scene: --target-mesh FILE and its options.
    add_mesh_arguments(p, roles=("target",))
    p.add_argument(
        "--method",
        default="affordance",
        help="affordance (default), naive, cvae, bc2-ee, bc2-joint, bc-ee or bc-joint",
    )
    p.add_argument("--skill", default="", help="skill checkpoint directory")
    p.add_argument("--affordance", default="", help="affordance checkpoint directory")
    p.add_argument(
        "--cvae", default="", help="CVAE checkpoint directory (--method cvae)"
    )
    p.add_argument("--bc2-ee", default="", help="BC2-EE checkpoint (--method bc2-ee)")
    p.add_argument(
        "--bc2-joint", default="", help="BC2-joint checkpoint (--method bc2-joint)"
    )
    p.add_argument("--bc-ee", default="", help="BC-EE checkpoint (--method bc-ee)")
    p.add_argument(
        "--bc-joint", default="", help="BC-joint checkpoint (--method bc-joint)"
    )
    p.add_argument(
        "--privileged-geometry",
        action="store_true",
        help="plan against the scene's meshes, not the perceived geometry",
    )
    p.add_argument("--video", default="", help="film the episode to this .mp4")
    p.add_argument(
        "--meshcat",
        action="store_true",
        help="draw the episode in Meshcat (its URL is printed) and publish it "
        "there for replay; waits for Enter at the end when run in a terminal",
    )
    p.add_argument("--json", action="store_true", help="JSON result on the last line")
    p.add_argument(
        "--threads",
        type=int,
        default=1,
        help="torch threads (default 1: the scorer's few small operations gain "
        "nothing from more, and lose much on a shared machine; 0: torch's default)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pydrake.common.yaml import yaml_dump_typed

    # A thin wrapper over the public API (w2s_drake/api.py), imported here to keep
    # `w2s --help` fast.
    from w2s_drake import api

    if args.threads < 0:
        raise ValueError(f"--threads must be >= 0, got {args.threads}")
    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    video = Path(args.video) if args.video else None
    if video is not None and video.suffix != ".mp4":
        raise ValueError(f"--video must be an .mp4 path, got {args.video!r}")
    apply_decomposition_timeout(args)
    target_mesh = ""
    mesh = user_object(args, "target")
    if mesh is not None:
        if args.scenario or args.scene:
            raise ValueError("--target-mesh goes with a generated scene only")
        # Repaired, scaled and rested once (scenes/user_object.py), then placed.
        prepared = mesh.prepare(seed=args.seed, field="--target-mesh")
        describe(prepared, "--target-mesh")
        target_mesh = str(prepared.path)
    if args.scenario:
        scenario = api.load_scenario(args.scenario)
    else:
        scenario = api.PipelineScenario(
            scene_file=args.scene,
            env_type=args.env_type,
            seed=args.seed,
            split=args.split,
            target_mesh=target_mesh,
            episode_seed=args.seed,
            # The task's shipped models (PipelineConfig's defaults are grasp's).
            pipeline=api.PipelineConfig.for_task(
                args.task,
                chooser=args.method,
                privileged_geometry=args.privileged_geometry,
            ),
        )
    config = scenario.pipeline
    if args.skill:
        config.skill = args.skill
    if args.affordance:
        config.affordance = args.affordance
    if args.cvae:
        config.cvae = args.cvae
    if args.bc2_ee:
        config.bc2_ee = args.bc2_ee
    if args.bc2_joint:
        config.bc2_joint = args.bc2_joint
    if args.bc_ee:
        config.bc_ee = args.bc_ee
    if args.bc_joint:
        config.bc_joint = args.bc_joint
    if config.task == "place":
        from w2s_drake.evaluation.methods import check_task

        # A baseline place cannot run yet is refused before its checkpoint is
        # looked for (the place defaults name none that exists).
        check_task([config.chooser], config.task)
    needed = {
        "skill": (config.skill, "w2s train-skill"),
        "affordance": (config.affordance, "w2s train-affordance"),
        "cvae": (config.cvae, "w2s train-baseline --method cvae"),
        "bc2-ee": (config.bc2_ee, "w2s train-baseline --method bc2-ee"),
        "bc2-joint": (config.bc2_joint, "w2s train-baseline --method bc2-joint"),
        "bc-ee": (config.bc_ee, "w2s train-baseline --method bc-ee"),
        "bc-joint": (config.bc_joint, "w2s train-baseline --method bc-joint"),
    }
    # The end-to-end policies run without the skill.
    end_to_end = config.chooser in ("bc-ee", "bc-joint")
    for what, (path, train) in needed.items():
        if config.chooser != what and (what != "skill" or end_to_end):
            continue
        if not (Path(shipped_path(path)) / "config.yaml").is_file():
            raise ValueError(
                f"no {what} checkpoint at {path} (train one: {train}; "
                "or --method naive)"
            )
    if config.task == "place":
        from w2s_drake.skills.bc_policy import check_policy

        # Before the place oracle's check of the scene (minutes): a skill of the
        # other task is refused at once.
        check_policy(Path(shipped_path(config.skill)), task="place")
    held = None
    try:
        if config.task == "place":
            scene, held = api.scenario_place_scene(scenario)
        else:
            scene = api.scenario_scene(scenario)
    except api.GenerationError as e:
        raise ValueError(f"no scene: {e}") from None
    if video is not None:
        video.parent.mkdir(parents=True, exist_ok=True)
        # The scenario (every setting) and the scene travel with the output.
        atomic_write_text(
            video.with_suffix(".scenario.yaml"), yaml_dump_typed(scenario)
        )
        api.save_scene(scene, video.with_suffix(".scene.yaml"))
    meshcat = None
    if args.meshcat:
        from pydrake.geometry import StartMeshcat

        meshcat = StartMeshcat()
        print(f"meshcat: {meshcat.web_url()}", flush=True)
    result = api.run_pipeline_episode(
        scene=scene,
        config=config,
        seed=scenario.episode_seed,
        video_path=str(video) if video else None,
        meshcat=meshcat,
        held=held,
    )
    verdict = (
        "succeeded"
        if result.success
        else f"failed at {result.stage}: {result.failure_reason}"
    )
    score = "" if math.isnan(result.score) else f", score {result.score:.2f}"
    print(
        f"{config.task} in env type {scene.env_type} (seed {scene.seed}, "
        f"{scene.target.source}), {config.chooser} start"
        f"{score}: {verdict}; "
        + ", ".join(f"{k} {v:.1f} s" for k, v in result.wall_s.items())
    )
    if video is not None:
        atomic_write_text(
            video.with_suffix(".result.json"),
            json.dumps(result.to_json(), indent=1, sort_keys=True),
        )
        if result.video:
            print(f"video: {video}")
    if args.json:
        print(json.dumps(result.to_json(), sort_keys=True))
    if meshcat is not None and sys.stdin.isatty():
        input(f"the episode is in Meshcat ({meshcat.web_url()}): press Enter to quit")
    return 0 if result.success else 1
