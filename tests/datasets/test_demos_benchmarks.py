"""The skills benchmark: a clear error without the oracle; figures with a stand-in."""

import pytest

from w2s_drake.datasets import benchmarks


def test_missing_episode_function_is_a_clear_error():
    with pytest.raises(ValueError, match="episode function is not available"):
        benchmarks.run(quick=True, episode_fn="no_such_module_w2s:run")


@pytest.mark.slow
def test_figures_with_a_synthetic_episode_function():
    pytest.importorskip("ray")
    figures = benchmarks.run(quick=True, episode_fn="w2s_test_episodes:slow_episode")
    assert figures["demos_bench_episodes"] == 4
    for key in (
        "demos_episodes_per_min_serial",
        "demos_episodes_per_min_1worker",
        "demos_episodes_per_min_2workers",
        "demos_ray_speedup_2workers",
        "demos_ray_utilisation_2workers",
    ):
        assert figures[key] > 0, key
    assert 0 <= figures["demos_bench_success_rate"] <= 1
