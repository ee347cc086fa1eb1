"""Where a rollout dataset's skill succeeds: success rates of the simulated rollouts
by env type, by the start's camera-to-target distance and by the target's angle off
the optical axis, with each bin's count and failure reasons, as JSON and a figure.

    python scripts/tools/rollout_stats.py \
        --data ~/w2s_data/rollouts_grasp_bands_v2_val \
        --out docs/results/rollouts_grasp_bands_v2_val_stats.png

The success rate from sampled starts is also the naive baseline's figure before
reaching (issue 14); the bins show how much of the sampled domain (the skill's start
domain widened by half its range, docs/affordance.md) the skill works from. The
camera-away negatives are left out (labelled without simulation).
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from w2s_drake.datasets.demo_dataset import DatasetLayoutError
from w2s_drake.datasets.rollout_dataset import RolloutDataset
from w2s_drake.fileio import atomic_write, atomic_write_json

DISTANCE_BINS_M = (0.10, 0.20, 0.25, 0.30, 0.35, 0.40, 0.50)
VIEW_BINS_RAD = (0.0, 0.05, 0.10, 0.15, 0.20, 0.30, 0.60)


def _rates(groups: np.ndarray, success: np.ndarray, keys) -> list[dict]:
    out = []
    for key in keys:
        m = groups == key
        n = int(m.sum())
        out.append(
            {
                "bin": key,
                "rollouts": n,
                "successes": int(success[m].sum()),
                "success_rate": float(success[m].mean()) if n else None,
            }
        )
    return out


def _binned(values: np.ndarray, success: np.ndarray, edges) -> list[dict]:
    index = np.digitize(values, edges)  # 0: below the first edge
    labels = (
        [f"< {edges[0]:g}"]
        + [f"{a:g}-{b:g}" for a, b in zip(edges[:-1], edges[1:], strict=True)]
        + [f">= {edges[-1]:g}"]
    )
    rows = _rates(index, success, range(len(labels)))
    for row in rows:
        row["bin"] = labels[row["bin"]]
    return [r for r in rows if r["rollouts"]]


def rollout_stats(ds: RolloutDataset) -> dict:
    """The simulated rollouts' success by env type, distance and view angle."""
    env, dist, view, success, reasons = [], [], [], [], {}
    for record in ds:
        sim = ~record.looking_away
        env += [record.env_type] * int(sim.sum())
        dist += list(record.distance_m[sim])
        view += list(record.view_angle_rad[sim])
        success += list(record.success[sim])
        for ok, why in zip(
            record.success[sim],
            np.asarray(record.failure_reason, dtype=object)[sim],
            strict=True,
        ):
            if not ok:
                key = (record.env_type, str(why).split(":")[0])
                reasons[key] = reasons.get(key, 0) + 1
    if not success:
        raise ValueError(f"{ds.root}: no simulated rollout recorded yet")
    env, dist, view = np.array(env), np.array(dist), np.array(view)
    success = np.array(success, dtype=bool)
    by_env = _rates(env, success, sorted(set(env.tolist())))
    for row in by_env:
        row["failure_reasons"] = {
            why: n for (e, why), n in sorted(reasons.items()) if e == row["bin"]
        }
    return {
        "data": str(ds.root),
        "scenes": len(ds),
        "rollouts": int(success.size),
        "successes": int(success.sum()),
        "success_rate": float(success.mean()),
        "by_env_type": by_env,
        "by_distance_m": _binned(dist, success, DISTANCE_BINS_M),
        "by_view_angle_rad": _binned(view, success, VIEW_BINS_RAD),
    }


def plot(stats: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = (
        ("by_env_type", "env type"),
        ("by_distance_m", "camera-to-target distance (m)"),
        ("by_view_angle_rad", "target off the optical axis (rad)"),
    )
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for ax, (key, xlabel) in zip(axes, panels, strict=True):
        rows = stats[key]
        ax.bar(range(len(rows)), [r["success_rate"] for r in rows], color="tab:green")
        ax.set_xticks(range(len(rows)), [str(r["bin"]) for r in rows], fontsize=8)
        for i, r in enumerate(rows):
            ax.annotate(
                f"n={r['rollouts']}",
                (i, r["success_rate"]),
                ha="center",
                va="bottom",
                fontsize=7,
            )
        ax.set_xlabel(xlabel)
        ax.set_ylim(0, max(0.1, 1.2 * max(r["success_rate"] for r in rows)))
    axes[0].set_ylabel("success rate")
    fig.suptitle(
        f"{Path(stats['data']).name}: {stats['successes']} / {stats['rollouts']} "
        f"simulated rollouts succeed ({stats['scenes']} scenes)",
        fontsize=10,
    )
    fig.tight_layout()
    atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    plt.close(fig)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, required=True, help="w2s rollouts --out")
    parser.add_argument("--out", type=Path, default=None, help="figure (.png)")
    parser.add_argument("--json-out", type=Path, default=None, help="stats (.json)")
    args = parser.parse_args()
    try:
        stats = rollout_stats(RolloutDataset(args.data))
    except (DatasetLayoutError, ValueError, OSError) as e:
        print(f"rollout_stats: {e}", file=sys.stderr)
        return 2
    if args.out:
        plot(stats, args.out)
    if args.json_out:
        atomic_write_json(args.json_out, stats)
    print(json.dumps(stats))
    return 0


if __name__ == "__main__":
    sys.exit(main())
