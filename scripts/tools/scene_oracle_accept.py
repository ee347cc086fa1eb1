"""Issue 21's acceptance figures with the bench's own function
(oracles.benchmarks.scene_oracle_figures), one env type at a time, with CPU seconds
beside the bench's wall seconds, appended as one JSON line per env type (with the
per-seed log) to --out; env types already there are skipped, so it resumes.

    python scripts/tools/scene_oracle_accept.py --task place \
        --out docs/results/scene_oracle_place_accept.jsonl
"""

import argparse
import json
import time
from pathlib import Path

from w2s_drake.oracles.benchmarks import scene_oracle_figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=["grasp", "place"], default="place")
    parser.add_argument("--env-types", default="1,2,3,4,5,6")
    parser.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    done = set()
    if args.out.exists():
        done = {
            json.loads(line)["env_type"] for line in args.out.read_text().splitlines()
        }
    for k in (int(x) for x in args.env_types.split(",")):
        if k in done:
            continue
        t_cpu, t_wall = time.process_time(), time.perf_counter()
        lines: list[str] = []
        figures = scene_oracle_figures(
            [k], list(range(args.seeds)), task=args.task, log=lines.append
        )
        row = {
            "task": args.task,
            "env_type": k,
            # This process only: coacd runs in subprocesses and is not counted.
            "cpu_s": time.process_time() - t_cpu,
            "wall_s": time.perf_counter() - t_wall,
            **figures,
            "log": lines,
        }
        args.out.parent.mkdir(parents=True, exist_ok=True)
        with open(args.out, "a") as f:
            f.write(json.dumps(row) + "\n")
        print(json.dumps({a: b for a, b in row.items() if a != "log"}), flush=True)


if __name__ == "__main__":
    main()
