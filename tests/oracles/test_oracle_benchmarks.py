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


def test_place_figures_are_named_for_the_place_task(monkeypatch):
    from w2s_drake.oracles import benchmarks
    from w2s_drake.scenes.generator import GenerationError

    asked = []

    def fake_generate(*, env_type, seed, task, config, oracle, rejections):
        # Seed 0 gets a scene at the second attempt, seed 1 none.
        asked.append((env_type, seed, task, oracle.__name__))
        rejections["no release pose through the open side"] += 1
        if seed == 1:
            raise GenerationError("no valid scene")

    monkeypatch.setattr(benchmarks, "generate_scene", fake_generate)
    figures = benchmarks.scene_oracle_figures([5], [0, 1], task="place")
    assert asked == [
        (5, 0, "place", "place_oracle_completes"),
        (5, 1, "place", "place_oracle_completes"),
    ]
    assert figures["scene_oracle_place_seeds"] == 2
    assert figures["scene_oracle_place_accept_rate_env5"] == 0.5
    assert figures["scene_oracle_place_attempts_env5"] == 1.5
    assert "scene_oracle_place_s_per_scene" in figures
    assert not any(k.startswith("scene_oracle_accept") for k in figures)
