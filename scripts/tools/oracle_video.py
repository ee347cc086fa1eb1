"""Run the grasp (or place) oracle in an open tabletop scene and film it.

Run: ``python scripts/tools/oracle_video.py [--task grasp|place] [--seed 3]
[--split val] [--out out/oracle_grasp.mp4]``

The episode is the one ``w2s demos`` would record for that seed: a library object
alone on the table (or a held object and a container), a start 15-40 cm away with
the wrist camera on the target, the scripted expert through the shared skill
execution at 30 Hz, and the DESIGN §5 outcome.
"""

import argparse
from pathlib import Path

from w2s_drake.datasets.episode import EpisodeSpec
from w2s_drake.oracles.oracle_episode import run_oracle_episode


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="grasp", choices=["grasp", "place"])
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--split", default="val", choices=["train", "val", "test"])
    parser.add_argument("--out", default=None, help="MP4 path")
    args = parser.parse_args()
    out = Path(args.out or f"out/oracle_{args.task}.mp4")
    out.parent.mkdir(parents=True, exist_ok=True)

    spec = EpisodeSpec(task=args.task, index=0, seed=args.seed, split=args.split)
    record = run_oracle_episode(spec, video_path=str(out))
    verdict = "succeeded" if record.success else f"failed: {record.failure_reason}"
    print(
        f"{args.task} oracle on {record.object_source}: {verdict} "
        f"({record.num_steps} skill steps); video: {out}"
    )


if __name__ == "__main__":
    main()
