"""How the grasp oracle's paths look: steps per demo, the share of steps that move
mostly sideways (across the approach axis z_E rather than along it) and the share
that turn at the oracle's rate limit. Behaviour cloning had trouble with exactly
those (docs/skills.md, "How the grasp skill reached the bar").

Either reads recorded demos or runs fresh oracle episodes with whatever w2s_drake is
first on the path, so an older checkout can be measured on the same episodes:

    python scripts/tools/demo_path_stats.py --data ~/w2s_data/oracle_val_grasp_v8 \
        --episodes 30
    git worktree add /tmp/w2s_old 0fb7bd1
    PYTHONPATH=/tmp/w2s_old python scripts/tools/demo_path_stats.py --run --split val \
        --seed 1 --episodes 30
"""

import argparse
import json
from pathlib import Path

import numpy as np
from tqdm import tqdm

import w2s_drake


def path_stats(actions: np.ndarray, turn_rate: float = 1.0 / 30) -> tuple[float, float]:
    """(sideways share, rate-limited turn share) of a demo's actions (T, 4, 4)."""
    a = actions[:-1]
    t = a[:, :3, 3]
    moving = np.linalg.norm(t, axis=1) > 1e-4
    sideways = np.abs(t[:, 2]) < np.linalg.norm(t[:, :2], axis=1)
    cos = (np.trace(a[:, :3, :3], axis1=1, axis2=2) - 1) / 2
    angle = np.arccos(np.clip(cos, -1, 1))
    return float(sideways[moving].mean()), float((angle > 0.95 * turn_rate).mean())


def _records(args):
    if args.data:
        from w2s_drake.datasets.demo_dataset import DemoDataset

        dataset = DemoDataset(Path(args.data))
        for index in dataset.indices[: args.episodes]:
            yield dataset.load(index)
        return
    from w2s_drake.datasets.demo_run import episode_seed
    from w2s_drake.datasets.episode import EpisodeSpec
    from w2s_drake.oracles.oracle_episode import run_oracle_episode

    for i in range(args.episodes):
        spec = EpisodeSpec(
            task="grasp", index=i, seed=episode_seed(args.seed, i), split=args.split
        )
        record = run_oracle_episode(spec)
        if record.success:
            yield record


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--data", help="a grasp demo dataset directory")
    source.add_argument("--run", action="store_true", help="run oracle episodes")
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--split", default="val")
    parser.add_argument("--seed", type=int, default=1, help="run seed (with --run)")
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    steps, sideways, limited = [], [], []
    for record in tqdm(_records(args), total=args.episodes, desc="demos"):
        s, r = path_stats(record.actions)
        steps.append(record.num_steps)
        sideways.append(s)
        limited.append(r)
    if not steps:
        raise SystemExit("no successful grasp demo to measure")
    print(
        json.dumps(
            {
                "w2s_drake": str(Path(w2s_drake.__file__).parent),
                "source": args.data or f"run split={args.split} seed={args.seed}",
                "demos": len(steps),
                "steps_mean": float(np.mean(steps)),
                "sideways_step_share": float(np.mean(sideways)),
                "rate_limited_turn_share": float(np.mean(limited)),
            }
        )
    )


if __name__ == "__main__":
    main()
