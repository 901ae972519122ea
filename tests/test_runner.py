"""Runner facts: determinism, control period, kinematic plant exactness, divergence handling."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import wmrsim
from wmrsim.controllers import CONTROLLERS, Controller, Observation
from wmrsim.kinematics import Pose, Twist
from wmrsim.runner import simulate

BASE = {
    "name": "unit",
    "duration": 1.0,
    "start": [[1.0, 0.5, 0.3], [-1.0, 0.2, 2.5]],
    "task": {"type": "pose", "goal": [0.0, 0.0, 0.0]},
    "controller": {"type": "polar_pose"},
    "limits": {"v_max": 0.5, "omega_max": 1.5},
}


def _scenario(**changes):
    return wmrsim.load_scenario({**BASE, **changes})


@pytest.mark.parametrize("plant", ["mujoco", "kinematic"])
def test_two_runs_give_identical_trajectories(plant):
    scenario = _scenario(plant=plant)
    a, _ = simulate(scenario, scenario.starts[1])
    b, _ = simulate(scenario, scenario.starts[1])
    for name, column in a.columns().items():
        np.testing.assert_array_equal(column, b.columns()[name], err_msg=name)
    np.testing.assert_array_equal(a.qpos, b.qpos)


@CONTROLLERS.register("test_recorder")
class Recorder(Controller):
    """Test controller: records when it is called and creeps forward."""

    calls: list[float] = []

    def command(self, obs: Observation, t: float) -> Twist:
        Recorder.calls.append(t)
        return Twist(0.05, 0.0)


@pytest.mark.parametrize("plant", ["mujoco", "kinematic"])
def test_controller_runs_every_control_period(plant):
    Recorder.calls = []
    scenario = _scenario(plant=plant, control_period=0.05, controller={"type": "test_recorder"})
    simulate(scenario, scenario.starts[0])
    np.testing.assert_allclose(Recorder.calls, np.arange(21) * 0.05, atol=1e-12)


def test_kinematic_plant_is_the_exact_unicycle():
    """plant: kinematic integrates q' = S(q) v_c: a constant command traces the exact arc."""
    scenario = wmrsim.load_scenario({
        **BASE, "plant": "kinematic", "start": [0.0, 0.0, 0.0],
        "controller": {"type": "polar_pose"}, "task": {"type": "pose", "goal": [0.0, 1.0, math.pi]},
        "limits": {"v_max": 0.4, "omega_max": 0.4, "a_max": 1e6, "alpha_max": 1e6},
    })
    traj, _ = simulate(scenario, scenario.starts[0])
    # x, y must lie on the circle implied by the recorded commands (exact integration)
    pose = Pose(0.0, 0.0, 0.0)
    for i in range(len(traj) - 1):
        pose = wmrsim.kinematics.integrate_unicycle(pose, traj.v_cmd[i], traj.omega_cmd[i], traj.dt)
        assert (traj.x[i + 1], traj.y[i + 1]) == pytest.approx((pose.x, pose.y), abs=1e-12)
    # wheel angles advance with r, b: left wheel angle = integral of (v - b omega) / r
    robot = wmrsim.robots.DiffDrive()
    world = wmrsim.world.build_world(robot, Pose(0.0, 0.0, 0.0), timestep=traj.dt)
    r, b = robot.params.r, robot.params.b
    left = np.sum((traj.v_cmd[:-1] - b * traj.omega_cmd[:-1]) / r) * traj.dt
    wheel = world.model.joint("diffdrive/wheel_left").qposadr[0]  # read by name, not a fixed index
    assert traj.qpos[-1, wheel] == pytest.approx(left, rel=1e-9)


@CONTROLLERS.register("test_blows_up")
class BlowsUp(Controller):
    """Test controller: fine for starts with x <= 0; from x > 0 its command turns NaN at t = 0.2 s."""

    def command(self, obs: Observation, t: float) -> Twist:
        if self.context.start.x > 0 and t >= 0.2:
            return Twist(math.nan, 0.0)
        return Twist(0.05, 0.0)


@pytest.mark.parametrize("plant", ["mujoco", "kinematic"])
def test_divergence_is_reported_and_other_cases_still_run(plant):
    scenario = _scenario(plant=plant, start=[[0.5, 0.0, 0.0], [-0.5, 0.0, 0.0]], controller={"type": "test_blows_up"})
    result = wmrsim.run(scenario)
    bad, good = result.cases
    assert bad.status == "diverged" and not bad.passed
    assert bad.time == pytest.approx(0.2)
    assert "non-finite" in bad.reason
    assert good.status == "ok"
    assert good.metrics["path_length"] == pytest.approx(0.05 * 0.9, abs=0.01)  # it really ran to the end
    assert not result.passed
    data = result.to_dict()["cases"][0]
    assert data["status"] == "diverged" and data["time"] == pytest.approx(0.2) and data["reason"]


def test_tipped_robot_is_detected(world):
    assert world.robot.is_upright(world.data)
    world.data.qpos[3:7] = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)  # rolled 90 degrees
    mujoco.mj_kinematics(world.model, world.data)
    assert not world.robot.is_upright(world.data)
