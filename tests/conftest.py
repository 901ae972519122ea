"""Shared fixtures: a compiled diff-drive world, and one short recorded run (1 s of parking from
one start) reused by the render, plot, report and replay tests so that the suite simulates it once."""

from __future__ import annotations

from pathlib import Path

import pytest

import wmrsim  # sets MUJOCO_GL before mujoco is imported
from wmrsim.kinematics import Pose
from wmrsim.robots import DiffDrive
from wmrsim.world import World, build_world


@pytest.fixture
def world() -> World:
    return build_world(DiffDrive(), Pose(0.0, 0.0, 0.0), timestep=0.001)

#: 1 s of polar parking from one start: the robot drives about 0.2 m and turns; coarse timestep
SHORT_PARKING = {
    "name": "short-parking",
    "description": "1 s of polar parking, for the rendering tests",
    "duration": 1.0,
    "timestep": 0.002,
    "control_period": 0.01,
    "start": [[0.8, 0.4, 0.0]],
    "task": {"type": "pose", "goal": [0.0, 0.0, 0.0]},
    "controller": {"type": "polar_pose", "k_rho": 3.0, "k_alpha": 8.0, "k_beta": -1.5},
    "limits": {"v_max": 0.5, "omega_max": 1.5, "a_max": 0.8, "alpha_max": 3.0},
    "score": {"path_length": {"min": 0.05}},
}


@pytest.fixture(scope="session")
def short_run():
    """(scenario, result) of SHORT_PARKING on the mujoco plant."""
    scenario = wmrsim.load_scenario(dict(SHORT_PARKING))
    return scenario, wmrsim.run(scenario)


@pytest.fixture(scope="session")
def recorded_dir(short_run, tmp_path_factory) -> Path:
    """A directory as ``wmrsim run --output DIR`` writes it (result, CSV, scenario.yaml, npz)."""
    from wmrsim.cli import write_output

    scenario, result = short_run
    directory = tmp_path_factory.mktemp("recorded")
    write_output(result, directory, scenario=scenario)
    return directory
