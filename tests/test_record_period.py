"""record_period: a decimated recording, whose every-step figures are still counted at every step."""

from __future__ import annotations

import numpy as np
import pytest

import wmrsim
from wmrsim import runner
from wmrsim.preflight import MAX_RECORDING_BYTES, recording_bytes
from wmrsim.scenario import ScenarioError

ROWS = ("t", "x", "y", "theta", "v", "omega", "lateral_velocity", "v_cmd", "omega_cmd", "saturated", "inputs",
        "joint_rates", "qpos")
#: counted at every physics step (trajectory.accumulate): equal to the full recording's
EVERY_STEP = ("peak_torque", "saturation_fraction", "max_lateral_slip", "effort", "energy")


@pytest.mark.parametrize("jit", ["0", "1"])
@pytest.mark.parametrize("name, overrides", [
    ("line_tracking", ["duration=4.0", "task.transient=1.0"]),
    ("car_line_tracking", ["duration=3.0", "task.transient=1.0"]),
    ("line_tracking_odometry", ["duration=3.0", "task.transient=1.0"]),  # the estimate columns, decimated too
    ("parking", ["duration=3.0", "limits.wheel_torque=0.3"]),  # saturating: the fraction counts every step
])
def test_a_decimated_run_records_the_full_runs_rows_and_counts_every_step(name, overrides, jit, monkeypatch):
    monkeypatch.setenv("WMRSIM_JIT", jit)
    scenario = wmrsim.load_scenario(name, overrides=overrides)
    full = runner.run_case(scenario, scenario.starts[0])
    decimated = runner.run_case(wmrsim.load_scenario(name, overrides=[*overrides, "record_period=0.007"]),
                                scenario.starts[0])
    a, b = full.trajectory, decimated.trajectory
    n = len(a) - 1
    rows = [*range(0, n + 1, 7), *([n] if n % 7 else [])]  # every 7th step and the last
    assert len(b) == len(rows) and b.dt == pytest.approx(0.007)
    for column in ROWS:  # the same physics: the rows are the full run's, bit for bit
        np.testing.assert_array_equal(np.asarray(getattr(b, column)), np.asarray(getattr(a, column))[rows], column)
    for column in a.extra:
        np.testing.assert_array_equal(b.extra[column], a.extra[column][rows], column)
    for metric in EVERY_STEP:
        assert decimated.metrics[metric] == pytest.approx(full.metrics[metric], rel=1e-12, abs=1e-15), metric
    if "wheel_torque" in str(overrides):
        assert 0.0 < full.metrics["saturation_fraction"] < 1.0  # the check counts something
    # the sampled ones (RMS over the rows) move a little, not a lot
    for metric in ("rms_position_error", "rms_cross_track_error"):
        if metric in full.metrics and full.metrics[metric] > 1e-4:
            assert decimated.metrics[metric] == pytest.approx(full.metrics[metric], rel=0.05), metric


def test_the_kernel_and_the_python_path_decimate_alike(monkeypatch):
    scenario = wmrsim.load_scenario("car_line_tracking", overrides=["duration=2.0", "task.transient=1.0",
                                                                    "record_period=0.01"])
    results = []
    for jit in ("1", "0"):
        monkeypatch.setenv("WMRSIM_JIT", jit)
        results.append(runner.run_case(scenario, scenario.starts[0]))
    for column in ROWS:
        np.testing.assert_array_equal(getattr(results[0].trajectory, column), getattr(results[1].trajectory, column))
    np.testing.assert_array_equal(results[0].trajectory.totals, results[1].trajectory.totals)
    assert results[0].metrics == results[1].metrics


@pytest.mark.parametrize("jit", ["0", "1"])
def test_a_diverged_decimated_run_keeps_the_rows_before_the_divergence(jit, monkeypatch):
    """A 400 N push from 0.5 s runs the robot away (found between two control instants); the decimated
    trajectory keeps the rows of the steps before the divergence (the full one's, every 5th)."""
    from wmrsim.runner import ClosedLoop

    monkeypatch.setenv("WMRSIM_JIT", jit)

    def run(record_period):
        scenario = wmrsim.load_scenario("parking", overrides=["duration=1.0", *record_period])
        loop = ClosedLoop(scenario, scenario.starts[0])
        while not loop.done:
            if loop.step >= 500:
                loop.data.xfrc_applied[loop.robot.base_body_id] = [400.0, 0, 0, 0, 0, 0]
            obs = loop.observe()
            if obs is not None:
                loop.apply(loop.controller.command(obs, obs.t))
        return loop.finish()

    (full, diverged), (decimated, also) = run([]), run(["record_period=0.005"])
    assert diverged is not None and "runaway" in diverged.reason and diverged.steps % 10 != 0
    assert (also.reason, also.t, also.steps) == (diverged.reason, diverged.t, diverged.steps)
    assert len(decimated) == -(-diverged.steps // 5) and len(full) == diverged.steps
    np.testing.assert_array_equal(decimated.x, full.x[::5])


def test_an_hour_of_line_tracking_fits_in_300_mb_at_100_hz():
    """The preflight's estimate of one case's recording (the MuJoCo run and its twin): 1.3 GB for 1 h
    at every physics step (2 h is refused), about 130 MB at record_period 0.01 s
    (scripts/long_run_memory.py measures the whole process: docs/performance.md)."""
    scenario = wmrsim.load_scenario("line_tracking")
    from wmrsim.runner import ClosedLoop

    loop = ClosedLoop(scenario, scenario.starts[0])
    nq, nu = loop.model.nq, loop.model.nu
    every_step = recording_bytes(duration=3600.0, timestep=0.001, nq=nq, nu=nu, mujoco_plant=True)
    decimated = recording_bytes(duration=3600.0, timestep=0.001, nq=nq, nu=nu, mujoco_plant=True, record_period=0.01)
    assert every_step > 1e9 and decimated < 0.15e9 and decimated == pytest.approx(every_step / 10, rel=1e-3)
    with pytest.raises(ScenarioError, match="record_period"):  # the message names the way out
        wmrsim.load_scenario("line_tracking", overrides=["duration=7200"])
    long = wmrsim.load_scenario("line_tracking", overrides=["duration=7200", "record_period=0.01"])
    assert long.steps_per_record == 10 and 2 * every_step > MAX_RECORDING_BYTES


@pytest.mark.parametrize("value", ["0.0015", "25.0", "-0.01"])
def test_a_record_period_off_the_step_grid_is_refused_naming_the_key(value):
    with pytest.raises(ScenarioError, match="record_period"):
        wmrsim.load_scenario("line_tracking", overrides=[f"record_period={value}"])
