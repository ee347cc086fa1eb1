"""Turn `w2s bench --json` output into the README's markdown table.

Run: ``w2s bench --json | tee docs/bench.log; python scripts/tools/bench_table.py
docs/bench.log`` (reads the JSON on the last line of the file). Several logs may be
given, e.g. a full run and a later ``--only skills`` rerun: a figure in a later log
replaces the earlier one.
"""

import json
import sys

# figure -> (what it is, target as text)
DESCRIPTIONS = {
    "perception_160x120_ms": (
        "wrist render + noise + segmentation + FPS, 160x120",
        "<= 5",
    ),
    "perception_160x120_render_ms": ("of which the depth + label render", ""),
    "perception_160x120_noise_segment_fps_ms": (
        "of which noise, segmentation, FPS",
        "",
    ),
    "perception_320x240_ms": ("the same at 320x240", ""),
    "station_camera_real_time_factor": (
        "station, 30 Hz camera controller, 2 ms step",
        ">= 5",
    ),
    "station_camera_real_time_factor_dt1ms": ("the same at a 1 ms step", ""),
    "scene_gen_env2_warm_s": ("slowest warm-cache scene type (dense clutter)", "<= 2"),
    "decomposition_mean_s": ("coacd decomposition per object, mean", ""),
    "plan_success_rate": ("reaching queries solved within 1 s", ">= 0.99"),
    "plan_median_ms": ("planning time, median", "<= 10"),
    "plan_p95_ms": ("planning time, 95th percentile", ""),
    "ompl_median_ms": ("OMPL RRT-Connect, same checker, same queries", ""),
    "plan_vs_ompl_median_ratio": ("ours / OMPL at the median", "<= 1"),
    "demos_episodes_per_min_1worker": (
        "oracle demo episodes per minute, 1 Ray worker",
        "",
    ),
    "demos_episodes_per_min_per_worker_2workers": ("the same per worker with 2", ""),
    "demos_ray_speedup_2workers": ("speed-up from 1 to 2 Ray workers", ">= 1.7"),
    "bc_policy_step_cpu_ms": (
        "policy step (FPS included), cpu preset, 1 thread",
        "<= 5",
    ),
    "bc_policy_step_paper_ms": ("policy step, paper preset, 1 thread", "<= 33"),
    "bc_train_samples_per_s": ("BC training throughput, cpu preset", ""),
}


def main() -> None:
    figures = {}
    for path in [a for a in sys.argv[1:] if not a.startswith("--")]:
        lines = open(path).read().strip().splitlines()
        figures.update(json.loads(lines[-1]))
    machine, cores = figures.pop("machine", "?"), figures.pop("cpu_count", "?")
    print(f"Machine: {machine}, {cores} cores.\n")
    print("| figure | value | target | what |")
    print("|---|---|---|---|")
    # The headline figures, in the order above; `--all` adds every other key.
    keys = [k for k in DESCRIPTIONS if k in figures]
    if "--all" in sys.argv:
        keys += [k for k in figures if k not in DESCRIPTIONS]
    for key in keys:
        what, target = DESCRIPTIONS.get(key, ("", ""))
        print(f"| `{key}` | {figures[key]} | {target} | {what} |")


if __name__ == "__main__":
    main()
