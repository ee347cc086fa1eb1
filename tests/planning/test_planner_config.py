import math

import pytest
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from w2s_drake.planning.planner_config import PlannerConfig


def test_yaml_round_trip():
    config = PlannerConfig(clearance=0.02, smoothing="kto", time_limit=0.5)
    text = yaml_dump_typed(config)
    assert yaml_load_typed(schema=PlannerConfig, data=text) == config
    # No wall clock (only max_iterations bounds the search) round-trips too.
    config = PlannerConfig(time_limit=math.inf, max_iterations=300)
    text = yaml_dump_typed(config)
    assert "time_limit: .inf" in text
    assert yaml_load_typed(schema=PlannerConfig, data=text) == config


@pytest.mark.parametrize(
    "field, value",
    [
        ("time_limit", 0.0),
        ("time_limit", float("nan")),
        ("time_limit", -math.inf),
        ("clearance", -0.01),
        ("max_step", -1.0),
        ("goal_bias", 1.0),
        ("smoothing", "bezier"),
        ("finger_width", 0.2),
        ("velocity_scale", 1.5),
        ("max_iterations", 0),
        ("num_threads", 0),
        ("retreat_distance", -0.1),
    ],
)
def test_bad_values_are_named(field, value):
    with pytest.raises(ValueError, match=field):
        PlannerConfig(**{field: value})
