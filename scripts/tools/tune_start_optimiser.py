"""Chooses the start optimiser's settings on validation scenes: for each generated
scene (validation objects, env types 1-6), the pipeline's observation, perceived
geometry and sampler starts, then the start-configuration program solved with each
iteration limit and each choice of initial starts (the sampler's first three, or
the best three by score of its first N, ``--ranked-from``); per setting the feasible
share, the chosen start's score (the objective), the cost evaluations and the CPU
time (median and worst). Writes the rows (JSON) and a plot.

Generating a scene (its oracle episode) and observing it cost most of a scene's
time: ``--cache DIR`` keeps the scene, its clouds and the sampler's draws, so a
later run with other settings reuses them.

Run: ``python scripts/tools/tune_start_optimiser.py --scenes-per-type 2 \\
    --limits 5,10,15,20,60 --out docs/results/start_optimiser_iterations``
"""

import argparse
import dataclasses as dc
import itertools
import json
import time
from pathlib import Path

import matplotlib
import numpy as np
import torch
from tqdm import tqdm

from w2s_drake.fileio import atomic_write_text
from w2s_drake.optimisation.start_configuration import (
    SolveStartConfiguration,
    best_starts,
)
from w2s_drake.oracles.grasp_episode import grasp_oracle_completes
from w2s_drake.pipeline import PipelineConfig, known_scene
from w2s_drake.pipeline.episode_diagram import _affordance
from w2s_drake.scenes.generator import GeneratorConfig, generate_scene
from w2s_drake.scenes.scene_file import load_scene
from w2s_drake.scenes.spec import save_scene
from w2s_drake.skills.kinematic_view import KinematicView
from w2s_drake.skills.scene_observation import (
    SceneObservation,
    TargetNotVisibleError,
    observe_scene,
)
from w2s_drake.skills.start_sampler import NoStartError, StartDomain, StartSampler

matplotlib.use("Agg")
from matplotlib import pyplot as plt  # noqa: E402


def scene_inputs(env_type: int, seed: int, config: PipelineConfig, cache, draws):
    """The scene, its observation and ``draws`` sampler starts (the first three are
    the pipeline's: the sampler draws one start after another from the same rng),
    read from ``cache`` (a folder) where an earlier run wrote them: generating a
    scene (its oracle episode) and observing it is most of a scene's CPU time."""
    folder = None if cache is None else cache / f"env{env_type}_seed{seed}"
    if folder is not None and (folder / "draws.npz").is_file():
        scene = load_scene(folder / "scene.yaml")
        saved = np.load(folder / "draws.npz")
        target_W, obstacles_W = saved["target_W"], saved["obstacles_W"]
        q_draws, sampler_cpu_s = saved["q"], saved["sampler_cpu_s"]
    else:
        scene = generate_scene(
            env_type=env_type,
            seed=seed,
            config=GeneratorConfig(split="val"),
            oracle=grasp_oracle_completes,
        )
        view = KinematicView(scene=scene, margin_m=config.sampler.margin_m)
        observation = observe_scene(view, seed=seed, config=config.observation)
        target_W, obstacles_W = observation.target_W, observation.obstacles_W
    known = known_scene(
        scene, SceneObservation(target_W, obstacles_W, np.zeros((0, 7)), 0, 0), config
    )
    sampler = StartSampler(
        scene=known, domain=StartDomain.load(Path(config.skill)), config=config.sampler
    )
    if folder is None or not (folder / "draws.npz").is_file():
        cpu0 = time.process_time()
        starts, _ = sampler.sample(np.random.default_rng([seed, 0x9199]), draws)
        sampler_cpu_s = time.process_time() - cpu0
        q_draws = np.stack([s.q for s in starts])
        if folder is not None:
            folder.mkdir(parents=True, exist_ok=True)
            save_scene(scene, folder / "scene.yaml")
            np.savez(
                folder / "draws.npz",
                target_W=target_W,
                obstacles_W=obstacles_W,
                q=q_draws,
                sampler_cpu_s=sampler_cpu_s,
            )
    return sampler, target_W, obstacles_W, q_draws, float(sampler_cpu_s)


def scene_rows(
    env_type: int,
    seed: int,
    limits: list[int],
    config: PipelineConfig,
    *,
    cache: Path | None = None,
    ranked_from: tuple[int, ...] = (3,),
    step_limits: tuple[float, ...] = (2.0,),
):
    model = _affordance(config.affordance)
    sampler, target_W, obstacles_W, q_draws, sampler_cpu_s = scene_inputs(
        env_type, seed, config, cache, max(ranked_from)
    )
    encoding = model.encode(target_W, obstacles_W)
    rows = []
    for draws, step, limit in itertools.product(ranked_from, step_limits, limits):
        # The best `starts` by score of the sampler's first `draws` starts (the
        # first `starts` draws as they are where draws == starts).
        cpu0 = time.process_time()
        initial = best_starts(model, encoding, q_draws[:draws], config.starts)
        ranking_cpu_s = time.process_time() - cpu0
        initial_logits = model.logits(encoding, np.stack(initial))
        result = SolveStartConfiguration(
            view=sampler.view,
            model=model,
            encoding=encoding,
            initial=initial,
            config=dc.replace(
                config.optimiser, max_iterations=limit, major_step_limit=step
            ),
        )
        rows.append(
            {
                "env_type": env_type,
                "seed": seed,
                "max_iterations": limit,
                "major_step_limit": step,
                "success": result.success,
                "score": result.score,
                "best_initial_score": float(1 / (1 + np.exp(-initial_logits.max()))),
                "solver": result.solver,
                "status": result.status,
                "cost_evaluations": result.cost_evaluations,
                "copies_kept_initial": sum(c["kept"] == "q0" for c in result.starts),
                "time_s": result.time_s,
                "cpu_s": result.cpu_s,
                "ranked_from": min(draws, len(q_draws)),
                "ranking_cpu_s": ranking_cpu_s,
                # The sampler's CPU time for all the draws cached for this scene.
                "sampler_draws": len(q_draws),
                "sampler_cpu_s": sampler_cpu_s,
            }
        )
    return rows


def setting(row: dict) -> tuple[int, float, int]:
    """A row's setting: iteration limit, SNOPT's major step limit, and N where the
    initial starts were the best three of the sampler's first N (3: as drawn)."""
    return (
        row["max_iterations"],
        row.get("major_step_limit", 2.0),
        row.get("ranked_from", 3),
    )


def setting_key(limit: int, step: float, ranked_from: int) -> str:
    key = str(limit) + ("" if step == 2.0 else f"/step{step:g}")
    return key + ("" if ranked_from <= 3 else f"/best3of{ranked_from}")


def summarise(rows: list[dict]) -> dict:
    out = {}
    for key in sorted({setting(x) for x in rows}, key=lambda k: k[::-1]):
        r = [x for x in rows if setting(x) == key]
        scores = [x["score"] for x in r if x["success"]]
        cpu = [x.get("cpu_s", np.nan) for x in r]
        out[setting_key(*key)] = {
            "max_iterations": key[0],
            "major_step_limit": key[1],
            "ranked_from": key[2],
            "scenes": len(r),
            "feasible": sum(x["success"] for x in r),
            "mean_score": float(np.mean(scores)) if scores else None,
            "mean_best_initial_score": float(
                np.mean([x["best_initial_score"] for x in r])
            ),
            "median_time_s": float(np.median([x["time_s"] for x in r])),
            "median_cpu_s": float(np.median(cpu)),
            "worst_cpu_s": float(np.max(cpu)),
            "median_cost_evaluations": float(
                np.median([x["cost_evaluations"] for x in r])
            ),
        }
    return out


def plot(summary: dict, path: Path) -> None:
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
    groups = sorted(
        {(v["major_step_limit"], v["ranked_from"]) for v in summary.values()}
    )
    for step, ranked_from in groups:
        rows = sorted(
            (
                v
                for v in summary.values()
                if (v["major_step_limit"], v["ranked_from"]) == (step, ranked_from)
            ),
            key=lambda v: v["max_iterations"],
        )
        limits = [v["max_iterations"] for v in rows]
        label = f"step limit {step:g}, best 3 of {ranked_from} sampler starts"
        (line,) = a.plot(limits, [v["mean_score"] for v in rows], "o-", label=label)
        a.axhline(rows[0]["mean_best_initial_score"], ls="--", c=line.get_color())
        b.plot(limits, [v["median_cpu_s"] for v in rows], "o-", label=label)
    a.legend(loc="lower right", fontsize=8)
    a.set(xlabel="SNOPT major iterations limit", ylabel="mean chosen score")
    b.set(xlabel="SNOPT major iterations limit", ylabel="median CPU time, s")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    n = max(v["scenes"] for v in summary.values())
    fig.suptitle(
        f"start optimiser on {n} validation scenes, dashed: the initial starts' best "
        "(scripts/tools/tune_start_optimiser.py)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes-per-type", type=int, default=2)
    ap.add_argument("--seeds", help="scene seeds (default: 0 .. scenes-per-type - 1)")
    ap.add_argument("--env-types", default="1,2,3,4,5,6")
    ap.add_argument("--limits", default="5,10,15,20,60")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument(
        "--cache",
        type=Path,
        help="a folder for the scenes, observations and sampler draws (reused)",
    )
    ap.add_argument("--step-limits", default="2", help="SNOPT major step limits to try")
    ap.add_argument(
        "--ranked-from",
        default="3",
        help="start from the best 3 of the sampler's first N starts, for each N",
    )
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
    seeds = (
        [int(x) for x in args.seeds.split(",")]
        if args.seeds
        else list(range(args.scenes_per_type))
    )
    jobs = [(e, s) for e in env_types for s in seeds]
    for env_type, seed in tqdm(jobs, desc="scenes"):
        if (env_type, seed) in done:
            continue
        try:
            rows += scene_rows(
                env_type,
                seed,
                limits,
                config,
                cache=args.cache,
                ranked_from=tuple(int(x) for x in args.ranked_from.split(",")),
                step_limits=tuple(float(x) for x in args.step_limits.split(",")),
            )
        except (TargetNotVisibleError, NoStartError, ValueError) as e:
            tqdm.write(f"env {env_type} seed {seed} skipped: {e}")
            continue
        atomic_write_text(rows_path, "".join(json.dumps(r) + "\n" for r in rows))
    summary = summarise(rows)
    atomic_write_text(args.out / "summary.json", json.dumps(summary, indent=1))
    plot(summary, args.out / "iterations.png")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
