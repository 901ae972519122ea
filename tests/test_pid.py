"""The per-wheel speed PI baseline: its anti-windup freezes the integral at the limits actually applied."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import wmrsim
from wmrsim.dynamics.pid import SpeedPI
from wmrsim.kinematics import Twist
from wmrsim.runner import simulate


def _integral_after(world, input_limits, steps: int = 50) -> tuple[np.ndarray, np.ndarray]:
    """The integral state and the last input after ``steps`` calls at rest, commanding 0.5 m/s
    (wheel-rate error 5.1 rad/s)."""
    model, data, robot = world.model, world.data, world.robot
    mujoco.mj_forward(model, data)
    loop = SpeedPI(SpeedPI.Params(k_p=0.05, k_i=1.0))
    loop.reset(model, data, robot, input_limits=input_limits)
    for _ in range(steps):
        tau = loop.inputs(Twist(0.5, 0.0), Twist(0.0, 0.0), Twist(0.0, 0.0), robot.pose(data))
    return loop._integral, tau


def test_anti_windup_freezes_the_integral_at_the_applied_wheel_torque(world):
    """k_p e = 0.26 N m: inside the actuators' 0.5 N m, outside a 0.1 N m wheel_torque limit."""
    applied = np.array([[-0.1, 0.1], [-0.1, 0.1]])
    integral, tau = _integral_after(world, applied)
    np.testing.assert_array_equal(integral, 0.0)
    assert tau == pytest.approx([0.05 * 0.5 / world.robot.params.r] * 2, rel=1e-6)  # k_p e alone: 0.256 N m
    # against the actuators' own range the same input is not clipped, and the integral runs
    assert np.all(_integral_after(world, None)[0] > 0.0)


def test_the_runner_hands_the_inner_loop_the_limits_it_clips_to(monkeypatch):
    seen = []
    original = SpeedPI.reset

    def reset(self, *args, **kwargs):
        original(self, *args, **kwargs)
        seen.append(self.input_limits.copy())

    monkeypatch.setattr(SpeedPI, "reset", reset)
    scenario = wmrsim.load_scenario("parking", overrides=[
        "duration=0.2", "start=[1.8, 0, 0]", "inner_loop={type: pid}", "limits.wheel_torque=0.1",
    ])
    traj, diverged = simulate(scenario, scenario.starts[0])
    assert diverged is None
    (limits,) = seen
    np.testing.assert_array_equal(limits, [[-0.1, 0.1], [-0.1, 0.1]])
    assert np.max(np.abs(traj.inputs)) == pytest.approx(0.1)  # the start asks for more: clipped there
