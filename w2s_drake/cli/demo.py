"""``w2s demo``: the station end to end: reach a box, grasp it, lift it, film it."""

from __future__ import annotations

import argparse
import dataclasses as dc
import json
from pathlib import Path

from w2s_drake.evaluation.station_demo import StationDemoConfig, run_station_demo
from w2s_drake.fileio import atomic_write_text


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "demo", help="scripted grasp in the station, with an offscreen video"
    )
    p.add_argument("--video", default="out/demo.mp4", help="MP4 path ('' for none)")
    p.add_argument("--seed", type=int, default=0, help="perception noise seed")
    p.add_argument("--box-yaw-deg", type=float, default=25.0)
    p.add_argument("--json", action="store_true", help="JSON result on the last line")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    config = StationDemoConfig(seed=args.seed, box_yaw_deg=args.box_yaw_deg)
    video = Path(args.video) if args.video else None
    if video is not None and video.suffix != ".mp4":
        raise ValueError(f"--video must be an .mp4 path, got {args.video!r}")
    if video is not None:
        # The config travels with the output, as for every output of the project.
        from pydrake.common.yaml import yaml_dump_typed

        atomic_write_text(video.with_suffix(".config.yaml"), yaml_dump_typed(config))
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
