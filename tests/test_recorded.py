"""The run directory round trip: what ``run --output DIR`` writes is what render/plot/report read."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from wmrsim.recorded import read_run
from wmrsim.scenario import ScenarioError


def test_replay_files_round_trip_every_array(short_run, recorded_dir):
    scenario, result = short_run
    run = read_run(recorded_dir)
    assert run.result == json.loads(json.dumps(result.to_dict()))
    assert dataclasses.replace(run.scenario, source=scenario.source) == scenario  # every validated field
    assert run.scenario.source == str(recorded_dir / "scenario.yaml")
    assert run.starts == list(scenario.starts)
    original = result.cases[0].trajectory
    loaded = run.trajectories[0]
    for field in dataclasses.fields(original):
        a, b = getattr(original, field.name), getattr(loaded, field.name)
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and np.array_equal(a, b), field.name
        elif field.name == "extra":
            assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
        else:
            assert a == b, field.name
    assert loaded.qpos.shape == (len(loaded), 9)  # the diffdrive world: free joint (7) + two wheel hinges
    assert (recorded_dir / "result.json").is_file() and (recorded_dir / "case_0.csv").is_file()


def test_a_directory_without_replay_files_is_refused_naming_the_file(recorded_dir, tmp_path):
    (tmp_path / "result.json").write_text((recorded_dir / "result.json").read_text())
    with pytest.raises(ScenarioError, match=r"scenario\.yaml: file not found.*--output DIR"):
        read_run(tmp_path)
    with pytest.raises(ScenarioError, match="not a directory"):
        read_run(tmp_path / "missing")
