"""Skill benchmarks: demonstration throughput, serial and with 1 and 2 Ray workers.

Every timed run is a real ``run_demos`` (episodes, HDF5 shards, manifest) into a
temporary directory, on the same seeded episodes, so the runs do the same work. The
processes are warmed up first (imports, caches, first diagram build), so the figures
measure steady-state throughput and the speed-up measures scaling, not start-up.
"""

import tempfile
import time
from pathlib import Path

from w2s_drake.datasets.demo_run import DEFAULT_EPISODE_FN, DemoRunConfig, run_demos
from w2s_drake.executor import ExecutorConfig, resolve

# The episode sample of every timed run.
BENCH_SEED = 20221
BENCH_TASK = "grasp"


def _timed_run(
    root: Path, name: str, episodes: int, fn: str, executor, seed: int = BENCH_SEED
) -> dict:
    config = DemoRunConfig(
        task=BENCH_TASK,
        episodes=episodes,
        seed=seed,
        split="train",
        out=str(root / name),
        shard_size=max(1, episodes // 2),
        executor=executor,
        episode_fn=fn,
    )
    t0 = time.perf_counter()
    summary = run_demos(config)
    summary["wall_s"] = time.perf_counter() - t0
    return summary


def run(quick: bool, *, episode_fn: str = DEFAULT_EPISODE_FN) -> dict:
    """Demo episodes per minute (serial, 1 and 2 Ray workers) and the Ray speed-up.

    Args:
        quick: 4 episodes per timed run instead of 12.
        episode_fn: the episode function (the oracle rollout by default; tests pass a
            synthetic one, whose figures say nothing about the oracle).

    Raises:
        ValueError: the episode function cannot be imported.
    """
    try:
        resolve(episode_fn)
    except ValueError as e:
        raise ValueError(
            f"skills benchmark: the episode function is not available ({e})"
        ) from e
    import ray

    episodes = 4 if quick else 12
    started_here = not ray.is_initialized()
    if started_here:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        with tempfile.TemporaryDirectory(prefix="w2s_bench_demos_") as tmp:
            root = Path(tmp)
            ray2 = ExecutorConfig(backend="ray", workers=2)
            # Warm-up: one episode in each of the two worker processes, and one in
            # this process (imports, caches, first diagram build), on other episodes
            # than the timed ones so no per-object cache is warm for those.
            warm = BENCH_SEED + 1
            _timed_run(root, "warmup", 2, episode_fn, ray2, seed=warm)
            _timed_run(root, "warmup_serial", 1, episode_fn, ExecutorConfig(), warm)
            serial = _timed_run(root, "serial", episodes, episode_fn, ExecutorConfig())
            one = _timed_run(
                root, "ray1", episodes, episode_fn, ExecutorConfig("ray", workers=1)
            )
            two = _timed_run(root, "ray2", episodes, episode_fn, ray2)
    finally:
        if started_here:
            ray.shutdown()

    def per_min(summary: dict) -> float:
        return 60.0 * summary["ran"] / summary["wall_s"]

    return {
        "demos_bench_episodes": episodes,
        "demos_episodes_per_min_serial": round(per_min(serial), 2),
        "demos_episodes_per_min_1worker": round(per_min(one), 2),
        "demos_episodes_per_min_2workers": round(per_min(two), 2),
        "demos_episodes_per_min_per_worker_2workers": round(per_min(two) / 2, 2),
        "demos_ray_speedup_2workers": round(per_min(two) / per_min(one), 3),
        # Share of the 2 workers' wall time spent inside episodes: near 1 means the
        # executor keeps both busy and any shortfall in speed-up is the machine's.
        "demos_ray_utilisation_2workers": round(two["busy_s"] / (2 * two["wall_s"]), 3),
        "demos_bench_success_rate": round(serial["success_rate"], 3),
    }
