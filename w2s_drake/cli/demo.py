"""``w2s demo``: the main job. The shipped learnt grasp and place skills, each in an
open scene on a test object, filmed to one MP4; ``--scripted`` runs the station demo
(a scripted IK grasp of a box) instead."""

from __future__ import annotations

import argparse
import dataclasses as dc
import json
from pathlib import Path

from w2s_drake.fileio import atomic_write_text


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "demo",
        help="the shipped learnt grasp and place skills in open scenes, filmed",
    )
    p.add_argument("--video", default="out/demo.mp4", help="MP4 path ('' for none)")
    p.add_argument("--seed", type=int, default=0, help="episode / noise seed")
    p.add_argument("--grasp-skill", default=None, help="grasp checkpoint directory")
    p.add_argument("--place-skill", default=None, help="place checkpoint directory")
    p.add_argument(
        "--scripted", action="store_true", help="the scripted station demo instead"
    )
    p.add_argument("--box-yaw-deg", type=float, default=25.0, help="--scripted only")
    p.add_argument("--json", action="store_true", help="JSON result on the last line")
    p.set_defaults(func=run)


def _video(args) -> Path | None:
    video = Path(args.video) if args.video else None
    if video is not None and video.suffix != ".mp4":
        raise ValueError(f"--video must be an .mp4 path, got {args.video!r}")
    return video


def _save_config(video: Path | None, config) -> None:
    if video is not None:
        # The config travels with the output, as for every output of the project.
        from pydrake.common.yaml import yaml_dump_typed

        atomic_write_text(video.with_suffix(".config.yaml"), yaml_dump_typed(config))


def run(args: argparse.Namespace) -> int:
    video = _video(args)
    if args.scripted:
        return _scripted(args, video)
    from w2s_drake.evaluation.skill_demo import SkillDemoConfig, run_skill_demo

    config = SkillDemoConfig(grasp_seed=args.seed, place_seed=args.seed)
    if args.grasp_skill:
        config.grasp_skill = args.grasp_skill
    if args.place_skill:
        config.place_skill = args.place_skill
    # A shipped skill that is not there yet is skipped, saying so; a checkpoint
    # named on the command line must exist.
    tasks = []
    for task, given in (("grasp", args.grasp_skill), ("place", args.place_skill)):
        path = Path(getattr(config, f"{task}_skill"))
        if given or (path / "config.yaml").is_file():
            tasks.append(task)
        else:
            print(f"no shipped {task} skill under {path}: its episode is skipped")
    if not tasks:
        print("no learnt skills shipped: running the scripted station demo")
        return _scripted(args, video)
    config.tasks = tasks
    _save_config(video, config)
    episodes = run_skill_demo(config, video=video)
    for e in episodes:
        verdict = "succeeded" if e.success else f"failed ({e.failure_reason})"
        print(
            f"learnt {e.task} skill on {e.object_source}: {verdict} in {e.steps} "
            f"steps at 30 Hz ({e.wall_s:.1f} s wall, setup included)"
        )
    if video is not None:
        print(f"video: {video}")
    if args.json:
        print(json.dumps([dc.asdict(e) for e in episodes], sort_keys=True))
    return 0


def _scripted(args, video: Path | None) -> int:
    from w2s_drake.evaluation.station_demo import StationDemoConfig, run_station_demo

    config = StationDemoConfig(seed=args.seed, box_yaw_deg=args.box_yaw_deg)
    _save_config(video, config)
    result = run_station_demo(config, video=video)
    print(
        f"grasp {'succeeded' if result.success else 'FAILED'}: object lifted "
        f"{100 * result.lift_m:.1f} cm; simulated {result.sim_time_s:.1f} s in "
        f"{result.wall_time_s:.1f} s ({result.real_time_factor:.2f}x real time with "
        f"the video camera); wrist camera saw {result.target_points_seen_at_start} "
        "target points at the start"
        + (f"; video: {result.video}" if result.video else "")
    )
    if args.json:
        print(json.dumps(dc.asdict(result), sort_keys=True))
    return 0 if result.success else 1
