import pytest

from w2s_drake.skills import benchmarks as bc_benchmarks


@pytest.mark.slow
def test_quick_benchmark_reports_positive_figures():
    figures = bc_benchmarks.run(quick=True)
    assert set(figures) == {
        "bc_policy_step_cpu_ms",
        "bc_policy_step_paper_ms",
        "bc_policy_step_cpu_thread_ms",
        "bc_policy_step_paper_thread_ms",
        "bc_train_samples_per_s",
    }
    assert all(v > 0 for v in figures.values())
    # The paper network is several times the cpu one.
    assert figures["bc_policy_step_paper_ms"] > figures["bc_policy_step_cpu_ms"]
