"""The computed-torque model: analytic (Fierro & Lewis 1997 + the wheel-coordinate model's wheels) against MuJoCo."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from wmrsim.dynamics.computed_torque import ComputedTorque, reduced_dynamics_mjcf
from wmrsim.robots.diffdrive import reduced_dynamics_analytic
from wmrsim.kinematics import Pose, Twist


def _set_state(world, pose: Pose, twist: Twist) -> None:
    world.robot.set_pose(world.data, pose)
    world.robot.set_twist(world.data, twist)
    mujoco.mj_forward(world.model, world.data)


def test_mbar_is_st_m_s_from_mj_fullM(world):
    """Mbar equals S^T M S with M from mj_fullM, and S maps (v, omega) onto MuJoCo's qvel."""
    _set_state(world, Pose(0.4, -0.3, 0.8), Twist(0.5, -0.7))
    model, data, robot = world.model, world.data, world.robot
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    S = robot.velocity_map(data)
    Mbar, _, _ = reduced_dynamics_mjcf(model, data, robot, Twist(0.5, -0.7))
    np.testing.assert_allclose(Mbar, S.T @ M @ S, rtol=1e-12)
    # S v reproduces the robot's velocity readout
    assert robot.twist(data) == pytest.approx((0.5, -0.7), abs=1e-12)
    assert robot.body_velocity(data)[1] == pytest.approx(0.0, abs=1e-12)


def test_analytic_and_mjcf_models_agree_at_random_states(world):
    rng = np.random.default_rng(7)
    model, data, robot = world.model, world.data, world.robot
    for _ in range(50):
        pose = Pose(*rng.uniform(-5, 5, size=2), rng.uniform(-np.pi, np.pi))
        twist = Twist(rng.uniform(-1.5, 1.5), rng.uniform(-3, 3))
        _set_state(world, pose, twist)
        M_mj, bias_mj, B_mj = reduced_dynamics_mjcf(model, data, robot, twist)
        M_an, bias_an, B_an = reduced_dynamics_analytic(robot.params, twist)
        np.testing.assert_allclose(M_an, M_mj, rtol=1e-6, atol=1e-6 * np.abs(M_mj).max())
        np.testing.assert_allclose(B_an, B_mj, rtol=1e-6, atol=1e-12)
        scale = np.abs(bias_mj).max()
        assert scale > 1e-3  # the Coriolis terms are not trivially zero (d != 0)
        np.testing.assert_allclose(bias_an, bias_mj, rtol=1e-6, atol=1e-6 * scale)


def test_coriolis_terms_follow_the_centre_of_mass_offset(world):
    """Vbar v = (-m_c d_c omega^2, m_c d_c v omega): zero when not turning, linear in v when turning."""
    p = world.robot.params
    _, straight, _ = reduced_dynamics_analytic(p, Twist(1.0, 0.0))
    _, turning, _ = reduced_dynamics_analytic(p, Twist(1.0, 2.0))
    friction = 2 * p.wheel_damping / p.r**2
    assert straight == pytest.approx([friction, 0.0])
    assert turning[0] == pytest.approx(-p.m_c * p.d_c * 4.0 + friction)
    assert turning[1] == pytest.approx(p.m_c * p.d_c * 2.0 + friction * p.b**2 * 2.0)


@pytest.mark.parametrize("model_source", ["mjcf", "analytic"])
def test_velocity_error_decays_at_the_inner_loop_gain(world, model_source):
    """With exact cancellation, e' = -K_c e (Fierro & Lewis 1997): a small step decays as exp(-K t)."""
    model, data, robot = world.model, world.data, world.robot
    for _ in range(300):
        mujoco.mj_step(model, data)
    loop = ComputedTorque(ComputedTorque.Params(k_v=20.0, k_omega=20.0, model=model_source))
    loop.reset(model, data, robot)
    command = Twist(0.05, 0.1)
    errors = []
    for _ in range(100):
        mujoco.mj_step1(model, data)
        measured = robot.twist(data)
        errors.append(np.subtract(command, measured))
        data.ctrl[:] = loop.inputs(command, Twist(0.0, 0.0), measured, robot.pose(data))
        mujoco.mj_step2(model, data)
    errors = np.array(errors)
    t = 0.1 - model.opt.timestep
    # discrete first-order decay at rate 20/s over 99 steps
    np.testing.assert_allclose(errors[-1], errors[0] * np.exp(-20.0 * t), rtol=0.1, atol=2e-4)
