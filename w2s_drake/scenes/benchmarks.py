"""Scene benchmarks for ``w2s bench --only scenes``.

Figures:
- ``scene_gen_env{K}_cold_s``: generating a grasp scene of type K with an empty
  decomposition cache (library meshes are decomposed on first use);
- ``scene_gen_env{K}_warm_s``: the same scene again, every mesh cached;
- ``scene_gen_place_env{K}_cold_s`` / ``_warm_s``: a place scene (quick: type 6 only);
- ``decomposition_mean_s`` / ``decomposition_max_s`` / ``decomposition_count``: coacd
  time per decomposed (non-convex) object during the cold runs.

Times are medians over seeds 0-2 (seed 0 with ``quick``), each cold run with a fresh
cache. Target: warm <= 2 s.
"""

from __future__ import annotations

import json
import statistics
import tempfile
import time
from pathlib import Path

from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.scenes.generator import GeneratorConfig, generate_scene


def _timed(**kwargs) -> float:
    start = time.perf_counter()
    generate_scene(**kwargs)
    return time.perf_counter() - start


def run(quick: bool = False) -> dict[str, float | int]:
    """Measures scene generation and decomposition times (see the module docstring)."""
    seeds = [0] if quick else [0, 1, 2]
    figures: dict[str, float | int] = {}
    times: list[float] = []
    for env_type in range(1, 7):
        cold, warm = [], []
        for seed in seeds:
            # A fresh cache per scene: every non-convex library mesh is decomposed.
            with tempfile.TemporaryDirectory(prefix="w2s_bench_cache_") as cache:
                config = GeneratorConfig(
                    decomposition=DecompositionConfig(cache_dir=cache)
                )
                kwargs = dict(env_type=env_type, seed=seed, config=config)
                cold.append(_timed(**kwargs))
                warm.append(_timed(**kwargs))
                times += _decomposition_times(Path(cache))
        figures[f"scene_gen_env{env_type}_cold_s"] = round(statistics.median(cold), 3)
        figures[f"scene_gen_env{env_type}_warm_s"] = round(statistics.median(warm), 3)
    for env_type in [6] if quick else [1, 4, 6]:
        with tempfile.TemporaryDirectory(prefix="w2s_bench_cache_") as cache:
            config = GeneratorConfig(decomposition=DecompositionConfig(cache_dir=cache))
            kwargs = dict(env_type=env_type, seed=0, task="place", config=config)
            figures[f"scene_gen_place_env{env_type}_cold_s"] = round(
                _timed(**kwargs), 3
            )
            figures[f"scene_gen_place_env{env_type}_warm_s"] = round(
                _timed(**kwargs), 3
            )
            times += _decomposition_times(Path(cache))
    figures["decomposition_count"] = len(times)
    if times:
        figures["decomposition_mean_s"] = round(statistics.mean(times), 3)
        figures["decomposition_max_s"] = round(max(times), 3)
    return figures


def _decomposition_times(cache: Path) -> list[float]:
    """coacd seconds of every decomposed (non-convex) mesh in a cache."""
    infos = [json.loads(p.read_text()) for p in cache.glob("meshes/*/info.json")]
    return [info["decomposition_s"] for info in infos if info["decomposed"]]
