"""Chooses the start optimiser's iteration limit on validation scenes: for each
generated scene (validation objects, env types 1-6), the pipeline's observation,
perceived geometry and sampler starts, then the start-configuration program solved
with each iteration limit; per limit the feasible share, the chosen start's score
(the objective) and the time. Writes the rows (JSON) and a plot.

Run: ``python scripts/tools/tune_start_optimiser.py --scenes-per-type 2 \\
    --limits 5,10,15,20,60 --out docs/results/start_optimiser_iterations``
"""

import argparse
import dataclasses as dc
import json
from pathlib import Path

import matplotlib
import numpy as np
import torch
from tqdm import tqdm

from w2s_drake.fileio import atomic_write_text
from w2s_drake.optimisation.start_configuration import (
    SolveStartConfiguration,
)
from w2s_drake.oracles.grasp_episode import grasp_oracle_completes
from w2s_drake.pipeline import PipelineConfig, known_scene
from w2s_drake.pipeline.episode_diagram import _affordance
from w2s_drake.scenes.generator import GeneratorConfig, generate_scene
from w2s_drake.skills.kinematic_view import KinematicView
from w2s_drake.skills.scene_observation import TargetNotVisibleError, observe_scene
from w2s_drake.skills.start_sampler import NoStartError, StartDomain, StartSampler

matplotlib.use("Agg")
from matplotlib import pyplot as plt  # noqa: E402


def scene_rows(env_type: int, seed: int, limits: list[int], config: PipelineConfig):
    scene = generate_scene(
        env_type=env_type,
        seed=seed,
        config=GeneratorConfig(split="val"),
        oracle=grasp_oracle_completes,
    )
    model = _affordance(config.affordance)
    view = KinematicView(scene=scene, margin_m=config.sampler.margin_m)
    observation = observe_scene(view, seed=seed, config=config.observation)
    known = known_scene(scene, observation, config)
    sampler = StartSampler(
        scene=known, domain=StartDomain.load(Path(config.skill)), config=config.sampler
    )
    starts, _ = sampler.sample(np.random.default_rng([seed, 0x9199]), config.starts)
    encoding = model.encode(observation.target_W, observation.obstacles_W)
    initial_logits = model.logits(encoding, np.stack([s.q for s in starts]))
    rows = []
    for limit in limits:
        result = SolveStartConfiguration(
            view=sampler.view,
            model=model,
            encoding=encoding,
            initial=[s.q for s in starts],
            config=dc.replace(config.optimiser, max_iterations=limit),
        )
        rows.append(
            {
                "env_type": env_type,
                "seed": seed,
                "max_iterations": limit,
                "success": result.success,
                "score": result.score,
                "best_initial_score": float(1 / (1 + np.exp(-initial_logits.max()))),
                "solver": result.solver,
                "status": result.status,
                "cost_evaluations": result.cost_evaluations,
                "copies_kept_initial": sum(c["kept"] == "q0" for c in result.starts),
                "time_s": result.time_s,
                "cpu_s": result.cpu_s,
            }
        )
    return rows


def summarise(rows: list[dict], limits: list[int]) -> dict:
    out = {}
    for limit in limits:
        r = [x for x in rows if x["max_iterations"] == limit]
        scores = [x["score"] for x in r if x["success"]]
        out[str(limit)] = {
            "scenes": len(r),
            "feasible": sum(x["success"] for x in r),
            "mean_score": float(np.mean(scores)) if scores else None,
            "mean_best_initial_score": float(
                np.mean([x["best_initial_score"] for x in r])
            ),
            "median_time_s": float(np.median([x["time_s"] for x in r])),
            "median_cpu_s": float(np.median([x.get("cpu_s", np.nan) for x in r])),
            "median_cost_evaluations": float(
                np.median([x["cost_evaluations"] for x in r])
            ),
        }
    return out


def plot(summary: dict, path: Path) -> None:
    limits = [int(k) for k in summary]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
    a.plot(limits, [summary[str(k)]["mean_score"] for k in limits], "o-")
    initial = summary[str(limits[0])]["mean_best_initial_score"]
    a.axhline(initial, ls="--", c="grey", label="best of the sampler's 3 starts")
    a.legend(loc="lower right")
    a.set(xlabel="SNOPT major iterations limit", ylabel="mean chosen score")
    b.plot(limits, [summary[str(k)]["median_time_s"] for k in limits], "o-")
    b.set(xlabel="SNOPT major iterations limit", ylabel="median time, s")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    n = summary[str(limits[0])]["scenes"]
    fig.suptitle(
        f"start optimiser on {n} validation scenes "
        "(scripts/tools/tune_start_optimiser.py)"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes-per-type", type=int, default=2)
    ap.add_argument("--env-types", default="1,2,3,4,5,6")
    ap.add_argument("--limits", default="5,10,15,20,60")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    torch.set_num_threads(1)
    limits = [int(x) for x in args.limits.split(",")]
    env_types = [int(x) for x in args.env_types.split(",")]
    config = PipelineConfig().with_shipped_paths()
    args.out.mkdir(parents=True, exist_ok=True)
    rows_path = args.out / "rows.jsonl"
    done = set()
    rows = []
    if rows_path.is_file():  # resume: scenes already measured are kept
        rows = [json.loads(line) for line in rows_path.read_text().splitlines()]
        done = {(r["env_type"], r["seed"]) for r in rows}
    jobs = [(e, s) for e in env_types for s in range(args.scenes_per_type)]
    for env_type, seed in tqdm(jobs, desc="scenes"):
        if (env_type, seed) in done:
            continue
        try:
            rows += scene_rows(env_type, seed, limits, config)
        except (TargetNotVisibleError, NoStartError, ValueError) as e:
            tqdm.write(f"env {env_type} seed {seed} skipped: {e}")
            continue
        atomic_write_text(rows_path, "".join(json.dumps(r) + "\n" for r in rows))
    summary = summarise(rows, limits)
    atomic_write_text(args.out / "summary.json", json.dumps(summary, indent=1))
    plot(summary, args.out / "iterations.png")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
