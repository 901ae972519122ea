"""The parking benchmark on the MuJoCo plant: the issue's figures, and computed torque against PI."""

from __future__ import annotations

import pytest

import wmrsim


@pytest.fixture(scope="module")
def parking():
    return wmrsim.run(wmrsim.load_scenario("parking"))


def test_every_case_parks_within_its_score(parking):
    assert parking.plant == "mujoco"
    assert len(parking.cases) >= 8
    for case in parking.cases:
        assert case.status == "ok"
        assert case.metrics["final_position_error"] <= 0.01
        assert case.metrics["final_heading_error"] <= 0.02
    assert parking.passed


def test_inner_loop_tracks_and_the_dynamics_cost_little(parking):
    """After the first 0.5 s (the task's transient) the robot follows its commands."""
    m = parking.metrics  # worst case over the starts
    assert m["rms_v_tracking_error"] <= 0.02
    assert m["rms_omega_tracking_error"] <= 0.05
    assert m["max_lateral_slip"] <= 0.02
    assert m["kinematic_deviation"] <= 0.05
    assert m["kinematic_deviation"] > 0.0  # the MuJoCo path is not the kinematic one


def test_computed_torque_tracks_better_than_speed_pi(parking):
    pid = wmrsim.run(wmrsim.load_scenario("parking", overrides=["inner_loop={type: pid}", "duration=4"]))
    ct = wmrsim.run(wmrsim.load_scenario("parking", overrides=["duration=4"]))
    assert all(case.status == "ok" for case in pid.cases)
    assert pid.metrics["rms_v_tracking_error"] > 3 * ct.metrics["rms_v_tracking_error"]
    assert pid.metrics["rms_omega_tracking_error"] > 2 * ct.metrics["rms_omega_tracking_error"]


def test_result_dict_follows_the_contract(parking):
    data = parking.to_dict()
    assert list(data) == [
        "scenario", "robot", "plant", "controller", "passed", "sim_steps", "wall_time_s", "twin_wall_time_s",
        "controller_time", "metrics", "numerical_error",
        "cases",
    ]
    assert data["sim_steps"] == 12000 * len(data["cases"])
    for case in data["cases"]:
        assert set(case) == {"start", "status", "passed", "failed", "metrics"}
    worst = max(c["metrics"]["final_position_error"] for c in data["cases"])
    assert data["metrics"]["final_position_error"] == worst
