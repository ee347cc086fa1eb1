"""Oracle-validated scene benchmarks for ``w2s bench --only scene_oracle``.

For each task, env type K and seed, ``generate_scene(env_type=K, seed=..., task=...,
oracle=scene_oracle(task))`` (grasp_oracle_completes, place_oracle_completes) runs
with the generator's attempt limit (GeneratorConfig.max_attempts). Figures, for the
grasp task as named here and for the place task with ``scene_oracle_place_`` for
``scene_oracle_`` (``scene_oracle_place_accept_rate_env{K}``, ...):

- ``scene_oracle_accept_rate_env{K}``: the fraction of seeds that gave a validated
  scene (the bar: >= 0.95);
- ``scene_oracle_s_per_scene_env{K}``: wall seconds spent on env type K (accepted and
  failed seeds alike) per accepted scene (the bar: <= 60);
- ``scene_oracle_attempts_env{K}``: mean attempts per seed;
- ``scene_oracle_seeds``: seeds per env type; ``scene_oracle_s_per_scene``: all
  seconds per accepted scene over every env type measured.

Full: seeds 0-9 of every type and task (grasp alone: 34 min on a loaded 2-core
machine, docs/scenes.md). ``quick``: seed 0 of types 1 and 6 for grasp, of type 1
for place, at most 10 attempts each. The
decomposition and grasp caches are the user's (``w2s scene --prepare-library`` warms
them), so the figures are for a warm library.
"""

from __future__ import annotations

import collections
import time

from w2s_drake.oracles.episode_setup import RolloutConfig
from w2s_drake.oracles.oracle_episode import scene_oracle
from w2s_drake.scenes.generator import GenerationError, GeneratorConfig, generate_scene


def scene_oracle_figures(
    env_types,
    seeds,
    *,
    task: str = "grasp",
    config: GeneratorConfig | None = None,
    oracle=None,
    log=None,
) -> dict[str, float | int]:
    """The figures of the module docstring for these env types and seeds of
    ``task`` (the generator's ``oracle`` hook: by default scene_oracle(task));
    ``log`` (a callable), if given, gets one line per seed."""
    config = config or GeneratorConfig()
    oracle = oracle or scene_oracle(
        task, RolloutConfig(decomposition=config.decomposition)
    )
    name = "scene_oracle" if task == "grasp" else f"scene_oracle_{task}"
    figures: dict[str, float | int] = {f"{name}_seeds": len(seeds)}
    total_s, total_accepted = 0.0, 0
    for env_type in env_types:
        accepted, attempts, seconds = 0, 0, 0.0
        for seed in seeds:
            rejections: collections.Counter[str] = collections.Counter()
            start = time.perf_counter()
            try:
                generate_scene(
                    env_type=env_type,
                    seed=seed,
                    task=task,
                    config=config,
                    oracle=oracle,
                    rejections=rejections,
                )
                ok = True
            except GenerationError:
                ok = False
            elapsed = time.perf_counter() - start
            tries = sum(rejections.values()) + ok
            accepted += ok
            attempts += tries
            seconds += elapsed
            if log is not None:
                top = rejections.most_common(1)
                log(
                    f"{task} env {env_type} seed {seed}: "
                    f"{'ok' if ok else 'FAILED'} after {tries} attempts, "
                    f"{elapsed:.0f} s"
                    + (f"; most rejected: {top[0][0]} ({top[0][1]}x)" if top else "")
                )
        figures[f"{name}_accept_rate_env{env_type}"] = round(accepted / len(seeds), 3)
        figures[f"{name}_attempts_env{env_type}"] = round(attempts / len(seeds), 2)
        figures[f"{name}_s_per_scene_env{env_type}"] = (
            round(seconds / accepted, 1) if accepted else float("inf")
        )
        total_s += seconds
        total_accepted += accepted
    figures[f"{name}_s_per_scene"] = (
        round(total_s / total_accepted, 1) if total_accepted else float("inf")
    )
    return figures


def run(quick: bool = False) -> dict[str, float | int]:
    """Measures oracle-validated scene generation of both tasks (see the module
    docstring)."""
    if quick:
        config = GeneratorConfig(max_attempts=10)
        return {
            **scene_oracle_figures([1, 6], [0], task="grasp", config=config),
            **scene_oracle_figures([1], [0], task="place", config=config),
        }
    seeds = list(range(10))
    return {
        **scene_oracle_figures(range(1, 7), seeds, task="grasp"),
        **scene_oracle_figures(range(1, 7), seeds, task="place"),
    }
