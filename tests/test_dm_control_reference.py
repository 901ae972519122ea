"""scripts/dm_control_reference.py computes what wmrsim computes, so throughput.py compares like with like."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

import wmrsim
from wmrsim.runner import simulate

SCRIPT = Path(__file__).parents[1] / "scripts" / "dm_control_reference.py"


def _reference():
    spec = importlib.util.spec_from_file_location("dm_control_reference", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_dm_control_reference_follows_wmrsims_trajectory():
    scenario = wmrsim.load_scenario("parking", overrides=["duration=3", "start=[1.8, 0.0, 0.0]"])
    _, steps, qpos = _reference().steps_per_second(scenario)
    traj, diverged = simulate(scenario, scenario.starts[0])
    assert diverged is None and steps == len(traj) - 1
    # the robot drove about a metre; the two loops agree to rounding, not merely roughly
    assert np.hypot(traj.x[-1] - traj.x[0], traj.y[-1] - traj.y[0]) > 0.5
    np.testing.assert_allclose(qpos, traj.qpos[-1], atol=1e-6)
