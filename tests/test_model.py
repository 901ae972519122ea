"""Golden facts of models/diffdrive.xml and its behaviour at rest and under torque."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from wmrsim.robots.diffdrive import reduced_dynamics_analytic
from wmrsim.kinematics import Twist


def test_golden_model_facts(world):
    model, robot = world.model, world.robot
    assert (model.nq, model.nv, model.nu) == (9, 8, 2)  # free joint + two wheel hinges; caster has no dof
    assert model.body_subtreemass[robot.base_body_id] == pytest.approx(8.95)
    p = robot.params
    assert p.m == pytest.approx(8.95)
    assert p.r == pytest.approx(0.0975)
    assert p.b == pytest.approx(0.19)
    assert 0.02 < p.d < 0.06  # centre of mass a few cm ahead of the axle (d != 0)
    np.testing.assert_allclose(robot.input_limits, [[-0.5, 0.5], [-0.5, 0.5]])
    for kind, names in {
        "joint": ["diffdrive/wheel_left", "diffdrive/wheel_right"],
        "actuator": ["diffdrive/wheel_left", "diffdrive/wheel_right"],
        "site": ["diffdrive/reference_point", "diffdrive/heading"],
        "camera": ["diffdrive/tracking", "top_down"],
    }.items():
        for name in names:
            getattr(model, kind)(name)  # raises KeyError if missing
    # actuator order is (left, right), each driving its own wheel
    assert [model.actuator(i).name for i in range(2)] == ["diffdrive/wheel_left", "diffdrive/wheel_right"]


def test_robot_rests_on_three_contacts(world):
    model, data, robot = world.model, world.data, world.robot
    for _ in range(500):
        mujoco.mj_step(model, data)
    touching = {model.geom(c.geom2).name for c in data.contact[: data.ncon]}
    assert touching == {"diffdrive/wheel_left", "diffdrive/wheel_right", "diffdrive/caster"}
    assert data.qpos[2] == pytest.approx(robot.params.r, abs=1e-3)  # P at axle height
    assert np.abs(data.qvel).max() < 1e-3  # at rest, not creeping
    # weight is shared between wheels and caster as the centre of mass position dictates
    forces = np.zeros(6)
    wheel_load = 0.0
    for i, c in enumerate(data.contact[: data.ncon]):
        mujoco.mj_contactForce(model, data, i, forces)
        if "wheel" in model.geom(c.geom2).name:
            wheel_load += forces[0]
    weight = robot.params.m * 9.81
    caster_x = 0.17
    assert wheel_load / weight == pytest.approx(1.0 - robot.params.d / caster_x, abs=0.01)


def test_straight_acceleration_matches_reduced_dynamics(world):
    """Equal wheel torques from rest: v' = Mbar^-1 Bbar tau (the reduced dynamics), to 1%."""
    model, data, robot = world.model, world.data, world.robot
    for _ in range(300):
        mujoco.mj_step(model, data)
    tau = np.array([0.3, 0.3])
    data.ctrl[:] = tau
    v0 = robot.twist(data).v
    t = 0.2
    for _ in range(int(t / model.opt.timestep)):
        mujoco.mj_step(model, data)
    Mbar, _, Bbar = reduced_dynamics_analytic(robot.params, robot.twist(data))
    expected = np.linalg.solve(Mbar, Bbar @ tau)[0]
    assert (robot.twist(data).v - v0) / t == pytest.approx(expected, rel=0.01)
    # and the robot really is a diff drive: v = r (wL + wR) / 2 without slipping
    wl, wr = robot.wheel_rates(data)
    assert robot.twist(data).v == pytest.approx(robot.params.r * (wl + wr) / 2, rel=0.005)


@pytest.mark.parametrize("tau", [(-0.2, 0.2), (0.1, 0.3)])
def test_mujoco_follows_the_reduced_dynamics_with_coriolis_terms(world, tau):
    """Integrate Mbar v' + Vbar v + Fbar = Bbar tau (the reduced dynamics) and compare with MuJoCo.

    Turning in place is the sharp case: with the centre of mass d ahead of P the robot creeps
    forward at v' = m_c d_c omega^2 / Mbar_11, which MuJoCo must reproduce (and does, because the
    single-point tyres do not resist yaw).
    """
    model, data, robot = world.model, world.data, world.robot
    for _ in range(300):
        mujoco.mj_step(model, data)
    tau = np.array(tau)
    data.ctrl[:] = tau
    dt, n = model.opt.timestep, 300
    state = np.array(robot.twist(data))
    for _ in range(n):
        mujoco.mj_step(model, data)
        Mbar, bias, Bbar = reduced_dynamics_analytic(robot.params, Twist(*state))
        state = state + dt * np.linalg.solve(Mbar, Bbar @ tau - bias)
    measured = np.array(robot.twist(data))
    np.testing.assert_allclose(measured, state, rtol=0.03, atol=2e-4)
    if tau[0] == -tau[1]:
        assert measured[0] > 1e-3  # the Coriolis creep is really there
    assert abs(robot.body_velocity(data)[1]) < 0.01 * max(abs(measured[0]), 0.1)
