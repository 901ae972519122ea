"""The car-like robot (models/carlike.xml): model facts, Ackermann geometry and turning radius measured
on MuJoCo, the kinematic car, S(q), the closed-form reduced model and the steering command mapping."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from wmrsim.dynamics.computed_torque import ComputedTorque, reduced_dynamics_mjcf
from wmrsim.kinematics import (
    Pose,
    Twist,
    ackermann_angles,
    car_constraint_matrix,
    car_vector_fields,
    integrate_car,
    steering_for_twist,
)
from wmrsim.robots import CarLike
from wmrsim.robots.base import STEERING_TORQUE, WHEEL_TORQUE
from wmrsim.world import build_world


@pytest.fixture
def car():
    return build_world(CarLike(), Pose(0.0, 0.0, 0.0), timestep=0.001)


def test_golden_model_facts(car):
    model, robot = car.model, car.robot
    # free joint (7 qpos) + 2 rear wheels + steering + 2 x (knuckle, front wheel)
    assert (model.nq, model.nv, model.nu, model.neq, model.ntendon) == (14, 13, 2, 2, 1)
    p = robot.params
    assert model.body_subtreemass[robot.base_body_id] == pytest.approx(3.74)
    assert p.m == pytest.approx(3.74)
    assert (p.L, p.b, p.r) == pytest.approx((0.33, 0.14, 0.05))
    assert p.l_r == pytest.approx(0.171, abs=1e-3)
    # yaw inertia about the centre of mass (f1tenth_gym's I_z = 0.04712)
    assert p.I_P - p.m * p.l_r**2 == pytest.approx(0.047, rel=0.01)
    data = mujoco.MjData(model)
    robot.set_pose(data, Pose(0, 0, 0))
    mujoco.mj_forward(model, data)
    assert data.subtree_com[robot.base_body_id][2] == pytest.approx(0.074, abs=1e-3)
    np.testing.assert_allclose(robot.input_limits, [[-1.0, 1.0], [-0.5, 0.5]])
    assert robot.input_kinds == (WHEEL_TORQUE, STEERING_TORQUE)
    for kind, names in {
        "joint": [f"carlike/{n}" for n in ("rear_left", "rear_right", "steering", "steer_left", "front_left",
                                            "steer_right", "front_right")],
        "actuator": ["carlike/drive", "carlike/steer"],
        "site": ["carlike/reference_point", "carlike/front_axle", "carlike/heading"],
        "camera": ["carlike/tracking", "top_down"],
        "tendon": ["carlike/differential"],
        "equality": ["carlike/ackermann_left", "carlike/ackermann_right"],
    }.items():
        for name in names:
            getattr(model, kind)(name)  # raises KeyError if missing
    caps = robot.capabilities
    assert not caps.can_turn_in_place
    assert caps.min_turning_radius == pytest.approx(0.33 / math.tan(0.419))
    assert caps.wheel_radius is None and caps.half_track is None  # no differential wheel pair
    assert "turn_in_place" not in robot.abilities


def test_rests_on_four_tyres_without_touching_its_own_chassis(car):
    model, data, robot = car.model, car.data, car.robot
    for _ in range(1000):
        mujoco.mj_step(model, data)
    pairs = {tuple(sorted((model.geom(c.geom1).name, model.geom(c.geom2).name))) for c in data.contact[: data.ncon]}
    assert pairs == {("carlike/" + w, "floor") for w in ("front_left", "front_right", "rear_left", "rear_right")}
    assert data.qpos[2] == pytest.approx(robot.params.r, abs=1e-3)
    assert np.abs(data.qvel).max() < 1e-3
    # the axle loads follow the centre of mass: the rear axle carries l_f / L of the weight
    forces, rear = np.zeros(6), 0.0
    for i, c in enumerate(data.contact[: data.ncon]):
        mujoco.mj_contactForce(model, data, i, forces)
        if "rear" in model.geom(c.geom1).name + model.geom(c.geom2).name:
            rear += forces[0]
    assert rear / (robot.params.m * 9.81) == pytest.approx(1.0 - robot.params.l_r / robot.params.L, abs=0.01)


def _drive(world, v: float, phi: float, seconds: float, *, record_from: float | None = None):
    """Drive at speed v [m/s] with the steering target phi [rad] under computed torque; returns the
    recorded (x, y, phi, delta_left, delta_right, phi_rate) rows after ``record_from`` [s]."""
    model, data, robot = world.model, world.data, world.robot
    robot.reset_command()
    loop = ComputedTorque(ComputedTorque.Params(k_v=20.0, k_omega=40.0, k_position=10.0))
    loop.reset(model, data, robot)
    command = Twist(v, v * math.tan(phi) / robot.params.L)
    rows = []
    dt = model.opt.timestep
    for i in range(round(seconds / dt)):
        mujoco.mj_step1(model, data)
        pose = robot.pose(data)
        robot.update_command(command, dt)
        tau = np.clip(loop.inputs(command, Twist(0.0, 0.0), robot.twist(data), pose),
                      robot.input_limits[:, 0], robot.input_limits[:, 1])
        data.ctrl[:] = tau
        mujoco.mj_step2(model, data)
        if record_from is not None and i * dt >= record_from:
            rows.append((pose.x, pose.y, robot.steering_angle(data), *robot.knuckle_angles(data),
                         data.qvel[robot.steer_dof]))
    return np.array(rows)


@pytest.mark.parametrize("phi", [-0.4, -0.2, 0.1, 0.25, 0.4])
def test_ackermann_geometry_on_mujoco(car, phi):
    """cot(delta_outer) - cot(delta_inner) = track / wheelbase within 1%, measured while rolling."""
    rows = _drive(car, 0.3, phi, 1.0, record_from=0.8)
    p = car.robot.params
    _, _, phis, left, right, _ = rows.T
    assert np.abs(phis - phi).max() < 0.005  # the steering reached its target
    inner, outer = (left, right) if phi > 0 else (right, left)
    geometry = np.abs(1.0 / np.tan(outer) - 1.0 / np.tan(inner))
    np.testing.assert_allclose(geometry, 2 * p.b / p.L, rtol=0.01)
    # the equality constraints hold the polynomial coupling, and the polynomial is Ackermann
    exact = np.array([ackermann_angles(x, wheelbase=p.L, half_track=p.b) for x in phis])
    assert np.abs(left - exact[:, 0]).max() < math.radians(0.2)
    assert np.abs(right - exact[:, 1]).max() < math.radians(0.2)


@pytest.mark.parametrize("phi", [0.15, 0.3, -0.35])
def test_turning_radius_is_wheelbase_over_tan_phi(car, phi):
    """At low speed and a fixed steering angle P circles with radius L / tan(phi), within 2%."""
    L = car.robot.params.L
    rows = _drive(car, 0.3, phi, 6.0, record_from=1.5)
    x, y = rows[:, 0], rows[:, 1]
    # algebraic circle fit: x^2 + y^2 + D x + E y + F = 0
    A = np.column_stack([x, y, np.ones_like(x)])
    D, E, F = np.linalg.lstsq(A, -(x**2 + y**2), rcond=None)[0]
    radius = math.sqrt(D * D / 4 + E * E / 4 - F)
    assert radius == pytest.approx(L / math.tan(abs(phi)), rel=0.02)
    assert np.sign(-E / 2) == np.sign(phi)  # the centre is on the side the car steers to


def test_steering_angle_and_rate_limits_hold_on_mujoco(car):
    """A command beyond the steering limit is saturated: the angle stays within +-0.419 rad (the
    model's stop, solreflimit 0.002 s, gives 0.25 mrad) and the rate within 3.2 rad/s (the servo
    overshoots the rate-limited target by 1.3%)."""
    rows = _drive(car, 0.5, 0.419, 1.5, record_from=0.0)
    _, _, phis, _, _, rates = rows.T
    assert np.abs(phis).max() <= 0.419 + 5e-4
    assert np.abs(rates).max() <= 3.2 * 1.02


def test_command_mapping_saturates_and_holds_near_zero_speed():
    robot = CarLike()
    robot.reset_command()
    dt = 0.001
    # far beyond the steering limit: the angle moves at the rate limit, then stops at the limit
    saturated = [robot.update_command(Twist(1.0, 10.0), dt) for _ in range(400)]
    assert all(saturated)
    assert robot.steering_target == pytest.approx(0.419)
    robot.reset_command()
    targets = [robot.steering_target for _ in range(300) if robot.update_command(Twist(1.0, 10.0), dt) or True]
    rates = np.diff([0.0, *targets]) / dt
    assert rates.max() == pytest.approx(3.2) and rates.min() >= 0.0  # full rate, never past the angle
    assert max(targets) == pytest.approx(0.419)
    # the rate changes by at most steering_accel_limit * dt per step (3% more at the landing step)
    assert np.abs(np.diff(rates)).max() <= 1.03 * 40.0 * dt
    # v = 0 with omega != 0 (a turn in place): no division by zero, the last angle is held
    robot.reset_command()
    for _ in range(100):
        robot.update_command(Twist(1.0, 1.0 * math.tan(0.05) / 0.33), dt)
    assert robot.steering_target == pytest.approx(0.05)
    robot.update_command(Twist(0.0, 2.0), dt)
    assert robot.steering_target == pytest.approx(0.05)
    assert steering_for_twist(0.0, 1.0, wheelbase=0.33, previous=0.2) == 0.2
    # reversing at the same curvature needs the same steering angle
    assert steering_for_twist(-1.0, -0.5, wheelbase=0.33, previous=0.0) == pytest.approx(
        steering_for_twist(1.0, 0.5, wheelbase=0.33, previous=0.0))


def test_kinematic_car_constraints_and_exact_integration():
    rng = np.random.default_rng(3)
    for _ in range(20):
        theta, phi = rng.uniform(-math.pi, math.pi), rng.uniform(-0.4, 0.4)
        G = car_vector_fields(theta, phi, wheelbase=0.33)
        np.testing.assert_allclose(car_constraint_matrix(theta, phi, wheelbase=0.33) @ G, 0.0, atol=1e-14)
    # exact integration: many small steps and one big step agree (constant v, phi)
    pose = Pose(0.3, -0.2, 0.7)
    one = integrate_car(pose, 1.2, 0.3, 2.0, wheelbase=0.33)
    many = pose
    for _ in range(2000):
        many = integrate_car(many, 1.2, 0.3, 0.001, wheelbase=0.33)
    np.testing.assert_allclose(one, many, atol=1e-9)
    # and a fine Euler integration of g1 v converges to it
    q = np.array([*pose, 0.3])
    for _ in range(200000):
        q = q + 1e-5 * car_vector_fields(q[2], q[3], wheelbase=0.33) @ np.array([1.2, 0.0])
    np.testing.assert_allclose(q[:2], one[:2], atol=1e-4)


def _set_state(world, pose: Pose, v: float, phi: float, phi_dot: float) -> None:
    robot = world.robot
    robot.set_pose(world.data, pose)
    robot.set_steering(world.data, phi)
    world.data.qvel[:] = robot.velocity_map(world.data) @ np.array([v, phi_dot])
    mujoco.mj_forward(world.model, world.data)


def test_velocity_map_satisfies_the_constraints_and_its_rate_is_the_derivative(car):
    model, data, robot = car.model, car.data, car.robot
    rng = np.random.default_rng(5)
    for _ in range(10):
        pose = Pose(*rng.uniform(-2, 2, size=2), rng.uniform(-math.pi, math.pi))
        phi, v, phi_dot = rng.uniform(-0.4, 0.4), rng.uniform(-2, 2), rng.uniform(-2, 2)
        _set_state(car, pose, v, phi, phi_dot)
        nu = np.array([v, phi_dot])
        assert robot.twist(data).v == pytest.approx(v, abs=1e-12)
        assert robot.body_velocity(data)[1] == pytest.approx(0.0, abs=1e-12)
        assert robot.twist(data).omega == pytest.approx(v * math.tan(phi) / robot.params.L, rel=1e-12)
        # S_dot nu against a finite difference of S nu along the motion
        h = 1e-6
        qpos = data.qpos.copy()
        S0 = robot.velocity_map(data) @ nu
        mujoco.mj_integratePos(model, data.qpos, data.qvel, h)
        S1 = robot.velocity_map(data) @ nu
        data.qpos[:] = qpos
        np.testing.assert_allclose((S1 - S0) / h, robot.velocity_map_rate(data, nu), rtol=1e-4, atol=1e-5)


def test_closed_form_reduced_model_agrees_with_mujoco(car):
    """Mbar and Bbar agree to 1e-6; the bias agrees where the closed form models it (steering still
    and straight: friction only); elsewhere it leaves out Coriolis terms, which are small."""
    model, data, robot = car.model, car.data, car.robot
    rng = np.random.default_rng(11)
    for _ in range(20):
        pose = Pose(*rng.uniform(-2, 2, size=2), rng.uniform(-math.pi, math.pi))
        phi, v, phi_dot = rng.uniform(-0.4, 0.4), rng.uniform(-2, 2), rng.uniform(-2, 2)
        _set_state(car, pose, v, phi, phi_dot)
        nu = np.array([v, phi_dot])
        M_mj, bias_mj, B_mj = reduced_dynamics_mjcf(model, data, robot, nu)
        M_cf, bias_cf, B_cf = robot.reduced_model(data, nu)
        np.testing.assert_allclose(M_cf, M_mj, rtol=1e-6, atol=1e-6 * np.abs(M_mj).max())
        np.testing.assert_allclose(B_cf, B_mj, rtol=1e-6, atol=1e-12)
    for v in (-1.0, 0.5, 2.0):
        _set_state(car, Pose(0.1, 0.2, 0.3), v, 0.0, 0.0)
        nu = np.array([v, 0.0])
        _, bias_mj, _ = reduced_dynamics_mjcf(model, data, robot, nu)
        _, bias_cf, _ = robot.reduced_model(data, nu)
        np.testing.assert_allclose(bias_cf, bias_mj, rtol=1e-6, atol=1e-9)
