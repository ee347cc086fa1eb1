"""Pipeline benchmarks: the start optimisation's time for all three starts (one
torch thread, the cpu preset) with its number of cost evaluations, and one deployed
episode's wall time by stage (w2s_drake/pipeline/), on seeded generated scenes of
env types 1-6 with the shipped grasp skill and affordance model.
"""

import numpy as np
import torch

from w2s_drake import MODELS_DIR
from w2s_drake.pipeline import (
    PipelineConfig,
    PipelineScenario,
    run_pipeline_episode,
    scenario_scene,
)

BENCH_SEED = 31
SKILL = MODELS_DIR / "skills" / "grasp_cpu"
AFFORDANCE = MODELS_DIR / "affordance" / "grasp_cpu"


def run(quick: bool) -> dict:
    """``start_optimisation_*`` and ``pipeline_stage_*_s`` (medians over episodes).

    Args:
        quick: env types 3 and 6 once each instead of 1-6.

    Raises:
        ValueError: the shipped affordance model is missing.
    """
    if not (AFFORDANCE / "config.yaml").is_file():
        raise ValueError(
            f"no shipped affordance model at {AFFORDANCE} (docs/affordance.md)"
        )
    torch.set_num_threads(1)
    env_types = (3, 6) if quick else (1, 2, 3, 4, 5, 6)
    results = []
    for env_type in env_types:
        scenario = PipelineScenario(
            env_type=env_type,
            seed=BENCH_SEED,
            episode_seed=BENCH_SEED,
            pipeline=PipelineConfig(skill=str(SKILL), affordance=str(AFFORDANCE)),
        )
        scene = scenario_scene(scenario)
        results.append(
            run_pipeline_episode(
                scene=scene, config=scenario.pipeline, seed=scenario.episode_seed
            )
        )
    solved = [r.optimiser for r in results if r.optimiser is not None]
    out: dict = {"pipeline_bench_episodes": len(results)}
    if solved:
        times = [s["time_s"] for s in solved]
        evaluations = [s["cost_evaluations"] for s in solved]
        out["start_optimisation_median_s"] = round(float(np.median(times)), 3)
        # CPU time (one torch thread): the figure to compare on a loaded machine.
        out["start_optimisation_median_cpu_s"] = round(
            float(np.median([s.get("cpu_s", np.nan) for s in solved])), 3
        )
        out["start_optimisation_cost_evaluations_median"] = int(np.median(evaluations))
        out["start_optimisation_ms_per_evaluation"] = round(
            1e3 * float(np.sum(times)) / max(1, int(np.sum(evaluations))), 1
        )
    for stage in ("observe", "know", "choose", "reach", "build", "skill"):
        values = [r.wall_s[stage] for r in results if stage in r.wall_s]
        if values:
            out[f"pipeline_stage_{stage}_s"] = round(float(np.median(values)), 2)
    out["pipeline_bench_successes"] = sum(r.success for r in results)
    return out


def run_evaluation(quick: bool) -> dict:
    """``evaluation_episodes_per_min_2workers``: ``w2s evaluate``'s throughput with
    two Ray workers (serial if Ray is missing), on a fresh directory: the naive
    method, plus ours where the shipped affordance model exists, in env types 3
    and 6 (quick: naive only, one seed) or 1-6, one episode per seed."""
    import importlib.util
    import tempfile

    from w2s_drake.evaluation.method_evaluation import EvaluationConfig
    from w2s_drake.executor import ExecutorConfig

    shipped = (AFFORDANCE / "config.yaml").is_file()
    methods = ["naive"] + (["affordance"] if shipped and not quick else [])
    ray = importlib.util.find_spec("ray") is not None
    with tempfile.TemporaryDirectory(prefix="w2s_bench_eval_") as out:
        config = EvaluationConfig(
            methods=methods,
            env_types=[3, 6] if quick else list(range(1, 7)),
            seeds=[0] if quick else [0, 1],
            episodes=1,
            seed=BENCH_SEED,
            out=out,
            pipeline=PipelineConfig(skill=str(SKILL), affordance=str(AFFORDANCE)),
            executor=ExecutorConfig(backend="ray" if ray else "serial", workers=2),
        )
        return evaluation_throughput(config)


def evaluation_throughput(config) -> dict:
    """Runs the evaluation ``config`` (an EvaluationConfig; its directory should be
    fresh) and returns its episodes per minute and counts."""
    from w2s_drake.evaluation.method_evaluation import evaluate

    report = evaluate(config)
    workers = config.executor.workers if config.executor.backend == "ray" else 1
    summary = report["summary"]
    return {
        f"evaluation_episodes_per_min_{workers}workers": round(
            report["episodes_per_minute"], 2
        ),
        "evaluation_bench_episodes": report["ran"],
        "evaluation_bench_methods": ",".join(config.methods),
        "evaluation_bench_successes": sum(
            m["overall"]["successes"] for m in summary["methods"].values()
        ),
        "evaluation_bench_no_scene": summary["no_scene"],
        "evaluation_bench_errors": summary["errors"],
    }
