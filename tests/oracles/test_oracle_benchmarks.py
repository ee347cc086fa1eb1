"""The oracle-validated scene benchmark's figures (w2s bench --only scene_oracle)."""

import dataclasses as dc

from w2s_drake.oracles.benchmarks import scene_oracle_figures
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.scenes.generator import GeneratorConfig, OracleVerdict

CONVEX = ["box", "cube", "cylinder", "sphere"]


def test_figures_count_accepted_seeds_and_attempts(tmp_path):
    config = GeneratorConfig(
        categories=CONVEX,
        max_attempts=3,
        decomposition=DecompositionConfig(cache_dir=str(tmp_path)),
    )
    calls = []

    def every_other(scene):
        # Rejects each seed's first scene; seed 1 gets no scene at all.
        calls.append(scene.seed)
        if scene.seed == 1:
            return OracleVerdict(False, "no grasp at all")
        return OracleVerdict(calls.count(scene.seed) >= 2, "try again")

    lines = []
    figures = scene_oracle_figures(
        [1], [0, 1], config=config, oracle=every_other, log=lines.append
    )
    assert figures["scene_oracle_seeds"] == 2
    assert figures["scene_oracle_accept_rate_env1"] == 0.5
    # Seed 0: two attempts; seed 1: all three.
    assert figures["scene_oracle_attempts_env1"] == 2.5
    assert 0 < figures["scene_oracle_s_per_scene_env1"] < float("inf")
    assert (
        figures["scene_oracle_s_per_scene"] == figures["scene_oracle_s_per_scene_env1"]
    )
    assert lines[0].startswith("grasp env 1 seed 0: ok after 2 attempts")
    assert lines[1].startswith("grasp env 1 seed 1: FAILED after 3 attempts")
    assert "no grasp at all (3x)" in lines[1]
    none = scene_oracle_figures(
        [1], [1], config=dc.replace(config, max_attempts=1), oracle=every_other
    )
    assert none["scene_oracle_accept_rate_env1"] == 0.0
    assert none["scene_oracle_s_per_scene_env1"] == float("inf")
