"""Every bundled scenario: a benchmark with sound gains, in the baseline, and deterministic.

Like dm_control's suite test, this runs over whatever scenarios are bundled, so a new scenario is
covered without editing a list.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import wmrsim
from wmrsim.controllers import CONTROLLERS
from wmrsim.runner import simulate
from wmrsim.scenario import bundled_scenarios

BASELINE = json.loads((Path(__file__).parents[1] / "benchmarks" / "baseline.json").read_text())


@pytest.mark.parametrize("name", bundled_scenarios())
def test_benchmark_scenario_is_in_the_baseline_with_its_starts(name):
    scenario = wmrsim.load_scenario(name)
    assert "benchmark" in scenario.tags
    assert scenario.controller.params.violated_conditions() == []
    entry = BASELINE["scenarios"][name]
    assert [case["start"] for case in entry["cases"]] == [list(start) for start in scenario.starts]
    assert all(case["passed"] for case in entry["cases"])


@pytest.mark.parametrize("name", bundled_scenarios())
def test_two_runs_give_identical_arrays(name):
    scenario = wmrsim.load_scenario(name, overrides=["duration=0.5", "task.transient=0"])
    first, _ = simulate(scenario, scenario.starts[-1])
    second, _ = simulate(scenario, scenario.starts[-1])
    for column, values in first.columns().items():
        np.testing.assert_array_equal(values, second.columns()[column], err_msg=column)
    np.testing.assert_array_equal(first.qpos, second.qpos)


@pytest.mark.parametrize("name", [n for n in CONTROLLERS.names() if CONTROLLERS.get(n).__module__.startswith("wmrsim.")])
def test_every_controller_is_listed_with_its_literature_reference(name):
    cls = CONTROLLERS.get(name)
    assert cls.description and cls.reference
    # the literature (authors and a year, or a book), never the lecture-note files of the repository
    assert re.search(r"(19|20)\d\d|Siciliano|Siegwart|Corke", cls.reference), cls.reference
    assert "seed" not in cls.reference.lower()
    assert "seed" not in (cls.__doc__ or "").lower()
