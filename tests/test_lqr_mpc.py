"""The optimal-control baselines: lqr_tracking, mpc_tracking and mpc_dynamic (docs/controllers.md).

LQR: its Riccati solution against scipy's, closed-loop eigenvalues, and the decay rate on the
kinematic plant. MPC: hard constraints in the commands, equality with the LQR when no constraint is
active, warm starts measured in OSQP iterations. The single-track model: its steady turn and
Jacobians. Each controller passes the tracking scenarios with its defaults and fails them with its
tracking weights zeroed.
"""

from __future__ import annotations

import copy
import math
import sys

import numpy as np
import pytest
import scipy.linalg

import wmrsim
from wmrsim.controllers import CONTROLLERS, ControllerContext, Observation
from wmrsim.controllers.lqr import expm_small, solve_dare
from wmrsim.kinematics import Pose, Twist
from wmrsim.limits import CommandLimits
from wmrsim.runner import ClosedLoop, run
from wmrsim.scenario import Scenario, ScenarioError, load_scenario, load_yaml, scenario_dir

pytest.importorskip("osqp")

FREE = {"v_max": 100.0, "omega_max": 100.0, "a_max": 1e6, "alpha_max": 1e6}


def _scenario(name: str, controller: dict, **changes) -> Scenario:
    raw = load_yaml((scenario_dir() / f"{name}.yaml").read_text())
    raw["controller"] = controller
    raw.update(changes)
    return load_scenario(raw, force=True)


# --- LQR ------------------------------------------------------------------------------------------
def test_doubling_riccati_equals_scipy_on_known_systems():
    rng = np.random.default_rng(3)
    for _ in range(5):
        A = rng.normal(size=(3, 3))
        B = rng.normal(size=(3, 2))
        Q = np.diag(rng.uniform(0.1, 5, 3))
        R = np.diag(rng.uniform(0.1, 5, 2))
        P = solve_dare(A, B, Q, R)
        expected = scipy.linalg.solve_discrete_are(A, B, Q, R)
        assert np.allclose(P, expected, rtol=1e-9, atol=1e-9)
    # the scalar case in closed form: p = a^2 p - (a b p)^2 / (r + b^2 p) + q
    a, b, q, r = 1.2, 0.5, 2.0, 0.3
    p = solve_dare(np.array([[a]]), np.array([[b]]), np.array([[q]]), np.array([[r]]))[0, 0]
    assert p == pytest.approx(a * a * p - (a * b * p) ** 2 / (r + b * b * p) + q, rel=1e-12)


def test_matrix_exponential_matches_scipy():
    rng = np.random.default_rng(0)
    for scale in (0.01, 1.0, 20.0):
        M = rng.normal(size=(7, 7)) * scale
        assert np.allclose(expm_small(M), scipy.linalg.expm(M), rtol=1e-12, atol=1e-12 * np.abs(scipy.linalg.expm(M)).max())


def _geometry(robot: str):
    loop = ClosedLoop(_scenario({"diffdrive": "circle_tracking", "carlike": "car_circle_tracking",
                                 "skidsteer": "skid_circle_tracking"}[robot], {"type": "lqr_tracking"}),
                      Pose(0.0, -1.5, 0.0))
    return loop.controller.context.geometry


@pytest.mark.parametrize("robot", ["diffdrive", "carlike"])
def test_closed_loop_eigenvalues_lie_inside_the_unit_circle(robot):
    controller = CONTROLLERS.get("lqr_tracking")()
    controller.reset(ControllerContext(limits=CommandLimits(), start=Pose(0, 0, 0), geometry=_geometry(robot)))
    for v_r, omega_r in [(0.3, 0.0), (0.3, 0.3), (1.0, -1.5), (0.0, 0.0), (-0.5, 0.4), (3.5, 1.75)]:
        _, _, closed = controller.gain(v_r, omega_r)
        assert np.max(np.abs(np.linalg.eigvals(closed))) < 1.0 - 1e-6, (v_r, omega_r)


def test_lqr_error_decays_at_the_predicted_rate_on_the_kinematic_plant():
    """A 5 cm offset from a straight reference at 0.3 m/s on the kinematic plant (control period =
    physics step, limits out of the way): the error's decay is the slowest closed-loop mode's."""
    dt = 0.001
    scenario = wmrsim.load_scenario({
        "name": "lqr_rate", "plant": "kinematic", "duration": 12.0, "timestep": dt, "control_period": dt,
        "start": [0.0, 0.05, 0.0], "limits": FREE, "controller": {"type": "lqr_tracking"},
        "task": {"type": "tracking", "reference": {"type": "line", "start": [0.0, 0.0], "heading": 0.0,
                                                   "timing": {"type": "constant", "speed": 0.3}}},
    })
    loop = ClosedLoop(scenario, scenario.starts[0])
    traj, diverged = loop.run()
    assert diverged is None
    _, _, closed = loop.controller.gain(0.3, 0.0)
    rate = np.log(np.max(np.abs(np.linalg.eigvals(closed)))) / dt  # [1/s], < 0
    x_r = 0.3 * traj.t
    error = np.hypot(x_r - traj.x, traj.y)
    window = (traj.t > 4.0) & (traj.t < 10.0)
    slope = np.polyfit(traj.t[window], np.log(error[window]), 1)[0]
    assert rate < -0.3
    assert slope == pytest.approx(rate, rel=0.05)


# --- MPC ------------------------------------------------------------------------------------------
class _Recording:
    """Wraps a controller's command() to keep every raw output."""

    def __init__(self, loop: ClosedLoop) -> None:
        self.commands: list[Twist] = []
        inner = loop.controller.command

        def command(obs, t):
            twist = inner(obs, t)
            self.commands.append(twist)
            return twist

        loop.controller.command = command


def test_mpc_commands_never_break_the_limits_they_are_given():
    """Tight limits that bind (the 1.4 m line start at v_max 0.35 m/s, a_max 0.3 m/s^2): every raw
    command within the speed and turn-rate bounds and each change within a_max and alpha_max over a period."""
    limits = {"v_max": 0.35, "omega_max": 0.8, "a_max": 0.3, "alpha_max": 1.0}
    scenario = _scenario("line_tracking", {"type": "mpc_tracking"}, limits=limits, duration=6.0, task={
        **load_yaml((scenario_dir() / "line_tracking.yaml").read_text())["task"], "transient": 3.0})
    loop = ClosedLoop(scenario, scenario.starts[0])
    recording = _Recording(loop)
    loop.run()
    commands = np.array(recording.commands)
    period = scenario.control_period
    assert np.max(np.abs(commands[:, 0])) <= 0.35 + 1e-9
    assert np.max(np.abs(commands[:, 1])) <= 0.8 + 1e-9
    assert np.max(np.abs(commands[:, 0])) > 0.35 - 1e-3  # the speed bound binds
    changes = np.abs(np.diff(commands, axis=0))
    tol = 1e-4  # OSQP's tolerance
    assert np.max(changes[:, 0]) <= 0.3 * period + tol
    assert np.max(changes[:, 1]) <= 1.0 * period + tol


def test_car_mpc_keeps_the_steering_and_its_rate_limit():
    scenario = _scenario("car_circle_fast", {"type": "mpc_dynamic"}, duration=9.0)
    loop = ClosedLoop(scenario, scenario.starts[0])
    recording = _Recording(loop)
    loop.run()
    geometry = loop.controller.context.geometry
    commands = np.array(recording.commands)
    moving = np.abs(commands[:, 0]) > 1e-3
    delta = np.arctan(geometry.wheelbase * commands[moving, 1] / commands[moving, 0])
    assert np.max(np.abs(delta)) <= geometry.steering_limit + 1e-9
    assert np.min(commands[:, 0]) >= -1e-9  # forward while the reference drives forward
    steps = np.abs(np.diff(delta))
    assert np.max(steps) <= geometry.steering_rate_limit * scenario.control_period + 1e-3


@pytest.mark.parametrize("scenario_name", ["circle_tracking", "car_circle_tracking"])
def test_mpc_without_active_constraints_is_the_lqr(scenario_name):
    """A constant reference, step = control period, limits far away: the MPC's first input equals
    the LQR's u_r - K e (its terminal cost is the LQR's Riccati solution) to 1e-6."""
    scenario = _scenario(scenario_name, {"type": "lqr_tracking"}, limits=FREE)
    lqr_loop = ClosedLoop(scenario, scenario.starts[0])
    mpc = CONTROLLERS.get("mpc_tracking")(CONTROLLERS.get("mpc_tracking").Params(
        step=scenario.control_period, horizon=15, tolerance=1e-11, max_iterations=100000))
    mpc.reset(lqr_loop.controller.context)
    lqr = lqr_loop.controller
    ref = lqr.context.trajectory.sample(6.0)  # on the circle at cruise: v_r, omega_r constant ahead
    for offset in [(0.002, -0.003, 0.004), (-0.003, 0.001, -0.005)]:  # within the first step's rate bounds
        pose = Pose(ref.x - offset[0] * math.cos(ref.theta) + offset[1] * math.sin(ref.theta),
                    ref.y - offset[0] * math.sin(ref.theta) - offset[1] * math.cos(ref.theta), ref.theta - offset[2])
        obs = Observation(t=6.0, pose=pose, twist=Twist(ref.v, ref.omega), reference=ref)
        expected, got = lqr.command(obs, 6.0), mpc.command(obs, 6.0)
        mpc._u_prev = None  # no rate bound from the previous call
        assert got.v == pytest.approx(expected.v, abs=1e-6)
        assert got.omega == pytest.approx(expected.omega, abs=1e-6)
        assert abs(got.v - ref.v) > 1e-4  # the feedback is there to compare


def test_warm_starts_cut_the_solver_iterations():
    iterations = {}
    for warm in (True, False):
        scenario = _scenario("figure8_tracking", {"type": "mpc_tracking", "warm_start": warm}, duration=4.0,
                             task={**load_yaml((scenario_dir() / "figure8_tracking.yaml").read_text())["task"],
                                   "transient": 2.0})
        loop = ClosedLoop(scenario, scenario.starts[0])
        loop.run()
        iterations[warm] = np.mean(loop.controller.iterations)
    assert iterations[True] < 0.8 * iterations[False], iterations


def test_mpc_needs_osqp_and_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "osqp", None)  # import osqp now raises ImportError
    with pytest.raises(ScenarioError, match=r"controller\.type.*pip install 'wmrsim\[mpc\]'"):
        _scenario("circle_tracking", {"type": "mpc_tracking"})


# --- the single-track model -----------------------------------------------------------------------
def _vehicle():
    loop = ClosedLoop(_scenario("car_circle_fast", {"type": "mpc_dynamic"}), Pose(0.0, -2.3, 0.0))
    return loop.controller.context.single_track


def test_single_track_steady_turn_is_an_equilibrium_with_the_understeer_gradient():
    vehicle = _vehicle()
    for v, r in [(3.5, 1.75), (1.0, -0.8), (6.0, 0.5)]:
        s, delta = vehicle.steady_turn(v, r)
        assert vehicle.accelerations(v, s, r, delta) == pytest.approx((0.0, 0.0), abs=1e-9)
        assert delta == pytest.approx(vehicle.L * r / v + vehicle.understeer_gradient * v * r, rel=1e-12)
        assert s * r < 0  # the rear axle slides outward
    # the mass and the tyres' loads: C_f + C_r = mu (C_S,f F_zf + C_S,r F_zr) with F_zf + F_zr = m g
    assert vehicle.m == pytest.approx(3.74, rel=1e-3)


def test_single_track_jacobians_match_finite_differences():
    vehicle = _vehicle()
    x = (3.0, -0.3, 1.2, 0.17)  # v, s, r, delta
    J_x, J_u = vehicle.jacobians(*x)
    numeric = np.zeros((2, 4))
    for i in range(4):
        step = np.zeros(4)
        step[i] = 1e-6
        numeric[:, i] = (np.array(vehicle.accelerations(*(np.array(x) + step)))
                         - np.array(vehicle.accelerations(*(np.array(x) - step)))) / 2e-6
    # accelerations(v, s, r, delta); jacobians: d/d(s, r) and d/d(v, delta)
    assert np.allclose(J_x, numeric[:, [1, 2]], rtol=1e-6, atol=1e-6)
    assert np.allclose(J_u, numeric[:, [0, 3]], rtol=1e-6, atol=1e-6)


# --- the scores catch a broken controller ---------------------------------------------------------
CASES = [("lqr_tracking", "line_tracking"), ("lqr_tracking", "circle_tracking"), ("lqr_tracking", "car_circle_tracking"),
         ("mpc_tracking", "line_tracking"), ("mpc_tracking", "circle_tracking"), ("mpc_tracking", "car_circle_tracking"),
         ("mpc_dynamic", "car_circle_tracking")]
ZEROED = {"q_along": 0.0, "q_cross": 0.0, "q_heading": 0.0}


@pytest.mark.parametrize("controller, scenario_name", CASES)
def test_passes_with_its_defaults_and_fails_with_its_tracking_weights_zeroed(controller, scenario_name):
    assert run(_scenario(scenario_name, {"type": controller})).passed
    broken = run(_scenario(scenario_name, {"type": controller, **ZEROED}))
    assert not broken.passed
    assert "rms_position_error" in broken.cases[0].failed


def test_zeroed_weights_are_refused_without_force():
    raw = load_yaml((scenario_dir() / "circle_tracking.yaml").read_text())
    raw["controller"] = {"type": "mpc_tracking", **ZEROED}
    with pytest.raises(ScenarioError, match="q_along > 0"):
        load_scenario(copy.deepcopy(raw))
