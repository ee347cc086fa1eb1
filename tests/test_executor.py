"""The executor: serial and Ray agree; exceptions and dying workers are reported."""

import pytest

from w2s_drake.executor import ExecutorConfig, map_unordered, resolve


def as_dict(results):
    return {item: (o.ok, o.value, o.error) for item, o in results}


def test_config_validation_names_bad_values():
    with pytest.raises(ValueError, match="backend: 'dask'"):
        ExecutorConfig(backend="dask")
    with pytest.raises(ValueError, match="workers: must be >= 1, got 0"):
        ExecutorConfig(workers=0)
    with pytest.raises(ValueError, match="max_retries: must be >= 0, got -1"):
        ExecutorConfig(max_retries=-1)
    with pytest.raises(ValueError, match="backend is 'serial'"):
        ExecutorConfig(ray_address="auto")


def test_config_round_trips_through_yaml():
    from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

    config = ExecutorConfig(backend="ray", workers=2, ray_address="auto")
    text = yaml_dump_typed(config)
    assert yaml_load_typed(schema=ExecutorConfig, data=text) == config
    assert yaml_load_typed(schema=ExecutorConfig, data="{}") == ExecutorConfig()


def test_resolve_names_what_is_wrong():
    assert resolve("w2s_test_jobs:square")(3) == 9
    with pytest.raises(ValueError, match="not 'package.module:function'"):
        resolve("w2s_test_jobs.square")
    with pytest.raises(ValueError, match="cannot import"):
        resolve("no_such_module_w2s:f")
    with pytest.raises(ValueError, match="has no nothing"):
        resolve("w2s_test_jobs:nothing")


def test_serial_runs_in_order_and_reports_exceptions():
    results = list(map_unordered("w2s_test_jobs:fail_on_three", range(6)))
    assert [item for item, _ in results] == list(range(6))
    for item, outcome in results:
        if item == 3:
            assert not outcome.ok
            assert outcome.error == "ValueError: three is not allowed"
        else:
            assert outcome.ok and outcome.value == item * item and outcome.attempts == 1


def test_serial_lets_keyboard_interrupt_through(monkeypatch):
    import w2s_test_jobs

    def interrupt(x):
        raise KeyboardInterrupt

    monkeypatch.setattr(w2s_test_jobs, "square", interrupt)
    with pytest.raises(KeyboardInterrupt):
        list(map_unordered("w2s_test_jobs:square", [1]))


def test_no_items_start_nothing():
    config = ExecutorConfig(backend="ray", workers=2)
    assert list(map_unordered("w2s_test_jobs:square", [], config=config)) == []
    ray = pytest.importorskip("ray")
    assert not ray.is_initialized()


@pytest.mark.slow
def test_ray_starts_and_stops_its_own_local_cluster():
    ray = pytest.importorskip("ray")
    if ray.is_initialized():
        pytest.skip("a Ray is already running in this process")
    config = ExecutorConfig(backend="ray", workers=1)
    results = as_dict(map_unordered("w2s_test_jobs:square", range(3), config=config))
    assert results == {x: (True, x * x, "") for x in range(3)}
    assert not ray.is_initialized()


@pytest.fixture(scope="module")
def local_ray():
    """One local Ray (2 CPUs) for the module's tests; shut down afterwards."""
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


@pytest.mark.slow
def test_ray_matches_serial(local_ray):
    serial = as_dict(map_unordered("w2s_test_jobs:fail_on_three", range(8)))
    config = ExecutorConfig(backend="ray", workers=2)
    ray_results = list(
        map_unordered("w2s_test_jobs:fail_on_three", range(8), config=config)
    )
    assert len(ray_results) == 8
    assert as_dict(ray_results) == serial


@pytest.mark.slow
def test_ray_retries_a_dying_worker_item(local_ray, tmp_path):
    config = ExecutorConfig(backend="ray", workers=2, max_retries=2)
    items = [(x, str(tmp_path)) for x in range(4)]
    results = dict(map_unordered("w2s_test_jobs:die_once", items, config=config))
    assert set(results) == set(items)
    for (x, _), outcome in results.items():
        # Every item killed its worker once, then succeeded on the retry.
        assert outcome.ok and outcome.value == x * x and outcome.attempts == 2


@pytest.mark.slow
def test_ray_reports_an_item_whose_worker_keeps_dying(local_ray):
    config = ExecutorConfig(backend="ray", workers=2, max_retries=1)
    results = dict(map_unordered("w2s_test_jobs:die_always", range(5), config=config))
    assert set(results) == set(range(5))
    assert not results[2].ok and results[2].attempts == 2
    assert results[2].error.startswith("worker died 2 times")
    for x in (0, 1, 3, 4):
        assert results[x].ok and results[x].value == x * x and results[x].attempts == 1
