"""The wall, parking_time_varying and open-loop scenarios: bundled, benchmark-tagged, deterministic."""

import numpy as np
import pytest

import wmrsim
from wmrsim.controllers import CONTROLLERS
from wmrsim.runner import simulate

SCENARIOS = ["wall_following", "parking_samson", "parking_chained_form", "open_loop_exercise"]


@pytest.mark.parametrize("name", SCENARIOS)
def test_bundled_and_tagged_benchmark(name):
    scenario = wmrsim.load_scenario(name)
    assert "benchmark" in scenario.tags
    assert scenario.controller.params.violated_conditions() == []


@pytest.mark.parametrize("name", SCENARIOS)
def test_two_runs_give_identical_arrays(name):
    scenario = wmrsim.load_scenario(name, overrides=["duration=0.5"])
    first, _ = simulate(scenario, scenario.starts[0])
    second, _ = simulate(scenario, scenario.starts[0])
    for column, values in first.columns().items():
        assert np.array_equal(values, second.columns()[column]), column
    assert np.array_equal(first.qpos, second.qpos)


@pytest.mark.parametrize("name", ["samson_time_varying", "chained_form", "wall_follower", "open_loop"])
def test_listed_with_a_seed_reference(name):
    cls = CONTROLLERS.get(name)
    assert cls.description and cls.seed_reference.startswith("seed 00")
