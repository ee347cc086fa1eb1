"""Rollout benchmarks: affordance rollouts per minute with 2 Ray workers, everything
included (scene generation and the oracle's check, the observation, sampling, the
diagram build, the skill's episodes), and the mean time of each stage per scene.

Every timed run is a real ``run_rollouts`` with the shipped grasp skill into a
temporary directory, on seeded scenes over env types 1-6.
"""

import tempfile
from pathlib import Path

import numpy as np

from w2s_drake import MODELS_DIR
from w2s_drake.affordance.rollout_run import RolloutRunConfig, run_rollouts
from w2s_drake.datasets.rollout_dataset import RolloutDataset
from w2s_drake.executor import ExecutorConfig

BENCH_SEED = 20222
SKILL = MODELS_DIR / "skills" / "grasp_cpu"


def run(quick: bool) -> dict:
    """``rollouts_per_min_2workers``, ``rollout_stage_<stage>_s`` (per scene, wall
    and, for generation and the rollouts, the worker's CPU seconds) and
    ``rollout_cpu_s_per_rollout``.

    Args:
        quick: 2 scenes of 4 starts instead of 6 scenes of 10.
    """
    scenes, starts = (2, 4) if quick else (6, 10)
    with tempfile.TemporaryDirectory(prefix="w2s_bench_rollouts_") as tmp:
        config = RolloutRunConfig(
            task="grasp",
            skill=str(SKILL),
            scenes=scenes,
            starts_per_scene=starts,
            away_per_scene=0,
            seed=BENCH_SEED,
            out=str(Path(tmp) / "ro"),
            executor=ExecutorConfig(backend="ray", workers=2),
        )
        summary = run_rollouts(config)
        records = list(RolloutDataset(Path(tmp) / "ro"))
    out = {
        "rollouts_per_min_2workers": round(summary["rollouts_per_minute"], 2),
        "rollouts_bench_scenes": summary["scenes"],
        "rollouts_bench_success_rate": round(summary["success_rate"], 3),
    }
    stages = ("generate_s", "observe_s", "sample_s", "build_s", "rollouts_s")
    stages += ("generate_cpu_s", "rollouts_cpu_s")
    for stage in stages:
        values = [r.timings[stage] for r in records if stage in r.timings]
        if values:
            out[f"rollout_stage_{stage}"] = round(float(np.mean(values)), 2)
    # CPU seconds per simulated rollout (a worker's own time: on a loaded machine
    # it compares where the wall-clock rate does not).
    cpu = [
        r.timings["rollouts_cpu_s"] for r in records if "rollouts_cpu_s" in r.timings
    ]
    simulated = sum(int((~r.looking_away).sum()) for r in records)
    if cpu and simulated:
        out["rollout_cpu_s_per_rollout"] = round(float(np.sum(cpu)) / simulated, 2)
    return out
