"""The closed loop's scalar hot path against the array reference it replaces.

The plants, the shaper and the computed torque work in plain floats every physics step
(docs/performance.md). These tests hold them to the array methods they stand for: the robots'
sparse maps equal the dense S(q) and S_dot nu, the scalar computed torque equals the array one,
and a whole run on the fast path follows the array path.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import wmrsim
from wmrsim.dynamics import INNER_LOOPS
from wmrsim.kinematics import Pose, Twist
from wmrsim.robots import ROBOTS
from wmrsim.robots.base import Robot
from wmrsim.runner import ClosedLoop
from wmrsim.world import build_world

ROBOT_NAMES = ("diffdrive", "skidsteer", "skidsteer_diffdrive_model", "carlike", "carlike_servo")


def _random_state(world, rng: np.random.Generator) -> None:
    """A random pose, velocities and (for the car) steering angle and command state."""
    robot, data = world.robot, world.data
    robot.set_pose(data, Pose(*rng.uniform(-3, 3, size=2), rng.uniform(-math.pi, math.pi)))
    if hasattr(robot, "set_steering"):
        robot.set_steering(data, rng.uniform(-0.35, 0.35))
        robot._phi_c, robot._phi_rate_c, robot._phi_accel_c = rng.uniform(-0.3, 0.3, size=3)
    data.qvel[:] = rng.normal(size=world.model.nv)
    mujoco.mj_forward(world.model, data)


@pytest.fixture(params=ROBOT_NAMES)
def robot_world(request):
    return build_world(ROBOTS.get(request.param)(), Pose(0.0, 0.0, 0.0), timestep=0.001)


def test_sparse_maps_are_the_dense_maps_on_map_dofs(robot_world) -> None:
    """S and S_dot nu on map_dofs equal the dense maps (bit for bit), which are zero elsewhere."""
    world, rng = robot_world, np.random.default_rng(3)
    robot, data = world.robot, world.data
    dofs = list(robot.map_dofs)
    others = [k for k in range(world.model.nv) if k not in dofs]
    for _ in range(20):
        _random_state(world, rng)
        pose, nu = robot.pose(data), tuple(rng.normal(size=2))
        S, rate = robot.velocity_map(data, pose), robot.velocity_map_rate(data, np.array(nu), pose)
        col0, col1, sparse_rate = robot.sparse_maps(data, data.qpos.tolist(), pose.theta, nu)
        assert col0 == S[dofs, 0].tolist() and col1 == S[dofs, 1].tolist()
        assert sparse_rate == rate[dofs].tolist()
        assert not S[others].any() and not rate[others].any()
        # the base class's array-based defaults give the same (what a plugin robot gets)
        assert Robot.sparse_maps(robot, data, data.qpos.tolist(), pose.theta, nu) == (col0, col1, sparse_rate)


def test_scalar_readouts_match_the_array_methods(robot_world) -> None:
    world, rng = robot_world, np.random.default_rng(5)
    robot, data = world.robot, world.data
    for _ in range(10):
        _random_state(world, rng)
        qd, twist = data.qvel.tolist(), robot.twist(data)
        assert robot.measured_nu(data, qd, *twist) == tuple(robot.pseudo_velocity(data, twist).tolist())
        assert robot.measured_nu(data, qd, *twist) == Robot.measured_nu(robot, data, qd, *twist)
        assert robot.rates(qd) == robot.actuator_rates(data.qvel).tolist()
        command, rate = Twist(*rng.normal(size=2)), Twist(*rng.normal(size=2))
        target, target_rate = robot.velocity_target(command, rate)
        assert robot.nu_target(*command, *rate) == (*target.tolist(), *target_rate.tolist())
        assert robot.angle_target(data, data.qpos.tolist()) == Robot.angle_target(robot, data, data.qpos.tolist())


#: a model error of every kind the robots take (no wheelbase: the differential drive and the skid-steer have none)
MODEL_ERROR = {"mass": 1.2, "yaw_inertia": 0.8, "com_offset": {"value": 0.01}, "wheel_radius": 1.05, "friction": 1.5}


@pytest.mark.parametrize("inner, params", [
    ("computed_torque", {}), ("computed_torque_friction", {}), ("robust_computed_torque", {}),
    ("robust_computed_torque", {"switching": "sign"}),
    # the friction feed-forward off: with it the sparse path maps nu_c to rates with the model's S, the
    # array law with the plant's
    ("computed_torque", {"model_error": MODEL_ERROR, "friction_compensation": False}),
    ("robust_computed_torque", {"model_error": MODEL_ERROR, "friction_compensation": False}),
])
def test_scalar_computed_torque_equals_the_array_law(robot_world, inner: str, params: dict) -> None:
    """step_inputs (one mj_mulM on the sparse S; two for the robust term; a model error's perturbed
    model at the plant's state) gives the inputs of inputs() (dense S^T M S) to rounding."""
    world, rng = robot_world, np.random.default_rng(11)
    robot = world.robot
    if inner == "computed_torque_friction" and robot.contact_slip_map() is None:
        pytest.skip("the friction loop needs a robot that slides")
    cls = INNER_LOOPS.get(inner)
    loop = cls(cls.Params(**params))
    try:
        loop.reset(world.model, world.data, robot)
    except NotImplementedError:
        pytest.skip(f"robot {robot.name!r} takes no model error")
    assert loop._sparse is not None  # the fast path applies to every bundled robot

    class State:  # what MuJoCoPlant holds after sense()
        pass

    for _ in range(20):
        _random_state(world, rng)
        mujoco.mj_step1(world.model, world.data)
        plant = State()
        plant.q, plant.qd = world.data.qpos.tolist(), world.data.qvel.tolist()
        pose, twist = robot.pose(world.data), robot.twist(world.data)
        plant.theta, (plant.v, plant.omega), plant.pose, plant.twist = pose.theta, twist, pose, twist
        command, rate = Twist(*rng.normal(size=2)), Twist(*rng.normal(size=2))
        fast = loop.step_inputs(*command, *rate, plant)
        reference = loop.inputs(command, rate, twist, pose)
        np.testing.assert_allclose(fast, reference, rtol=1e-9, atol=1e-12 * np.abs(reference).max())


@pytest.mark.parametrize("name, overrides", [
    ("parking", []), ("car_line_tracking", ["task.transient=0.5"]), ("skid_parking", []), ("goalkeeper_shots", []),
])
def test_a_run_on_the_fast_path_follows_the_array_path(name: str, overrides: list[str],
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """The same case with the inner loop's scalar path switched off (the array law every step):
    the trajectories agree to rounding (1e-8 m, rad, m/s). The Python path both times (the
    compiled kernel, tests/test_compiled.py, reproduces it bit for bit)."""
    monkeypatch.setenv("WMRSIM_JIT", "0")
    scenario = wmrsim.load_scenario(name, overrides=["duration=1.5", *overrides])

    def run(fast: bool):
        loop = ClosedLoop(scenario, scenario.starts[0])
        assert loop._kernel is None
        if not fast:
            loop.inner._sparse = None
        while not loop.done:
            obs = loop.observe()
            loop.apply(loop.controller.command(obs, obs.t))
        return loop.finish()[0]

    fast, reference = run(True), run(False)
    for column in ("x", "y", "theta", "v", "omega", "lateral_velocity"):
        # 1e-8: the drive friction feed-forward's smoothed sign (slope f / eps at rest) amplifies rounding
        np.testing.assert_allclose(getattr(fast, column), getattr(reference, column), rtol=0, atol=1e-8)
    np.testing.assert_allclose(fast.inputs, reference.inputs, rtol=0, atol=1e-7)
    np.testing.assert_array_equal(fast.saturated, reference.saturated)
    assert np.abs(fast.inputs).max() > 1e-3  # the run drives the robot


@pytest.mark.parametrize("name, overrides", [
    ("parking", []), ("car_line_tracking", ["task.transient=0.5"]), ("line_tracking_odometry", ["task.transient=0.5"]),
    ("line_tracking_slip", ["task.transient=0.5"]), ("goalkeeper_shots", []),
])
def test_the_pose_only_twin_follows_the_full_kinematic_plant(name: str, overrides: list[str]) -> None:
    """The kinematic twin skips the joints only where nothing reads them: its path is the full
    kinematic plant's exactly, a ball included, and odometry too, whose encoders (the wheels) the lean
    twin advances once a control period by S times the twist's integral (ClosedLoop.move_wheels)."""
    from wmrsim.runner import simulate
    from wmrsim.scenario import Plant

    scenario = wmrsim.load_scenario(name, overrides=["duration=1.5", *overrides])
    full, _ = simulate(scenario, scenario.starts[0], plant=Plant.kinematic)
    twin, _ = simulate(scenario, scenario.starts[0], plant=Plant.kinematic, pose_only=True)
    np.testing.assert_array_equal(twin.x, full.x)
    np.testing.assert_array_equal(twin.y, full.y)
    assert np.ptp(full.x) + np.ptp(full.y) > 1e-3  # it moved
