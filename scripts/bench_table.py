"""Turn `w2s bench --json` output into the README's markdown table.

Run: ``w2s bench --json | tee docs/bench.log; python scripts/bench_table.py
docs/bench.log`` (reads the JSON on the last line of the file).
"""

import json
import sys

# figure -> (what it is, target as text)
DESCRIPTIONS = {
    "perception_160x120_ms": ("wrist render + noise + segmentation + FPS, 160x120", "<= 5 ms"),
    "perception_160x120_render_ms": ("  of which depth + label render", ""),
    "perception_160x120_noise_segment_fps_ms": ("  of which noise, segmentation, FPS", ""),
    "perception_320x240_ms": ("the same at 320x240", ""),
    "station_camera_real_time_factor": ("station sim with a 30 Hz camera controller, 2 ms step", ">= 5x"),
    "station_camera_real_time_factor_dt1ms": ("the same at a 1 ms step", ""),
}


def main() -> None:
    lines = open(sys.argv[1]).read().strip().splitlines()
    figures = json.loads(lines[-1])
    print(f"Machine: {figures.pop('machine', '?')}, {figures.pop('cpu_count', '?')} cores.\n")
    print("| figure | value | target | what |")
    print("|---|---|---|---|")
    for key, value in figures.items():
        what, target = DESCRIPTIONS.get(key, ("", ""))
        print(f"| `{key}` | {value} | {target} | {what.strip()} |")


if __name__ == "__main__":
    main()
