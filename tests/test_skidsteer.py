"""The skid-steer robot (models/skidsteer.xml): model facts, the ICR kinematics, the floor friction
(scenario ``surface``), chi and the turning-in-place torque measured on MuJoCo, and the friction-aware
computed torque against the plain one."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import wmrsim
from wmrsim.cli import main
from wmrsim.dynamics.friction_torque import friction_force
from wmrsim.kinematics import Pose, integrate_skid, integrate_unicycle, skid_wheels_to_twist, twist_to_skid_wheels
from wmrsim.robots import ROBOTS, SkidSteer, SkidSteerDiffDriveModel
from wmrsim.robots.base import WHEEL_TORQUE
from wmrsim.robots.skidsteer import GRAVITY, MEASURED_CHI
from wmrsim.runner import make_task, simulate
from wmrsim.disturbances import Surface
from wmrsim.scenario import ScenarioError
from wmrsim.world import build_world

TYRES = ("wheel_front_left", "wheel_rear_left", "wheel_front_right", "wheel_rear_right")


@pytest.fixture
def skid():
    return build_world(SkidSteer(), Pose(0.0, 0.0, 0.0), timestep=0.001)


def test_golden_model_facts(skid):
    model, robot = skid.model, skid.robot
    # free joint (7 qpos) + 4 wheels; two side motors on two tendons; two belts
    assert (model.nq, model.nv, model.nu, model.neq, model.ntendon) == (11, 10, 2, 2, 2)
    p = robot.params
    assert model.body_subtreemass[robot.base_body_id] == pytest.approx(16.5)
    assert (p.m, p.r, p.b, p.a) == pytest.approx((16.5, 0.098, 0.188, 0.131))
    assert p.x_c == pytest.approx(0.0, abs=1e-12)
    assert (p.chi, p.x_icr) == (MEASURED_CHI, 0.0)
    np.testing.assert_allclose(robot.input_limits, [[-12.0, 12.0], [-12.0, 12.0]])
    assert robot.input_kinds == (WHEEL_TORQUE, WHEEL_TORQUE)
    # each side's torque goes half to each of its wheels
    B = robot.input_map()
    np.testing.assert_allclose(B[robot.left_dofs], [[0.5, 0.0], [0.5, 0.0]])
    np.testing.assert_allclose(B[robot.right_dofs], [[0.0, 0.5], [0.0, 0.5]])
    for kind, names in {
        "joint": [f"skidsteer/{n}" for n in TYRES],
        "geom": [f"skidsteer/{n}" for n in TYRES],
        "actuator": ["skidsteer/left", "skidsteer/right"],
        "tendon": ["skidsteer/drive_left", "skidsteer/drive_right"],
        "equality": ["skidsteer/belt_left", "skidsteer/belt_right"],
        "site": ["skidsteer/reference_point", "skidsteer/heading"],
        "camera": ["skidsteer/tracking", "top_down"],
    }.items():
        for name in names:
            getattr(model, kind)(name)  # raises KeyError if missing
    caps = robot.capabilities
    assert caps.can_turn_in_place and caps.min_turning_radius == 0.0
    # the differential drive that moves like it: the effective half track chi b
    assert caps.half_track == pytest.approx(MEASURED_CHI * 0.188) and caps.wheel_radius == pytest.approx(0.098)
    naive = build_world(SkidSteerDiffDriveModel(), Pose(0.0, 0.0, 0.0), timestep=0.001).robot
    assert naive.params.chi == 1.0 and naive.capabilities.half_track == pytest.approx(0.188)


def test_rests_on_one_contact_per_tyre_carrying_a_quarter_of_the_weight(skid):
    model, data, robot = skid.model, skid.data, skid.robot
    for _ in range(1000):
        mujoco.mj_step(model, data)
    pairs = {tuple(sorted((model.geom(c.geom1).name, model.geom(c.geom2).name))) for c in data.contact[: data.ncon]}
    assert pairs == {("floor", "skidsteer/" + w) for w in TYRES}
    assert data.ncon == 4
    force = np.zeros(6)
    for i in range(data.ncon):
        mujoco.mj_contactForce(model, data, i, force)
        assert force[0] == pytest.approx(16.5 * GRAVITY / 4.0, rel=1e-3)
    assert np.abs(data.qvel).max() < 1e-4


def test_icr_kinematics():
    r, b, chi = 0.098, 0.188, 1.49
    wl, wr = twist_to_skid_wheels(0.4, 0.7, r=r, b=b, chi=chi)
    assert skid_wheels_to_twist(wl, wr, r=r, b=b, chi=chi) == pytest.approx((0.4, 0.7))
    # opposite side rates: omega is chi times smaller than the differential drive's
    assert skid_wheels_to_twist(-1.0, 1.0, r=r, b=b, chi=chi).omega == pytest.approx(r / (chi * b))
    # with x_ICR the point x_ICR ahead of P moves as a unicycle; P slides sideways at -x_ICR omega
    start, x = Pose(0.3, -0.2, 0.4), 0.05
    end = integrate_skid(start, 0.5, 1.2, 0.7, x_icr=x)
    q = integrate_unicycle(Pose(start.x + x * math.cos(0.4), start.y + x * math.sin(0.4), 0.4), 0.5, 1.2, 0.7)
    assert (end.x + x * math.cos(end.theta), end.y + x * math.sin(end.theta)) == pytest.approx((q.x, q.y))
    h = 1e-6
    step = integrate_skid(start, 0.5, 1.2, h, x_icr=x)
    lateral = (-(step.x - start.x) * math.sin(0.4) + (step.y - start.y) * math.cos(0.4)) / h
    assert lateral == pytest.approx(-x * 1.2, rel=1e-4)


def test_velocity_map_is_the_icr_model_and_keeps_the_belts(skid):
    robot, data = skid.robot, skid.data
    S = robot.velocity_map(data)
    qvel = S @ np.array([0.3, 0.8])
    v_left, v_right = robot.actuator_rates(qvel)
    assert skid_wheels_to_twist(v_left, v_right, r=0.098, b=0.188, chi=MEASURED_CHI) == pytest.approx((0.3, 0.8))
    # the two wheels of a side turn at one rate (the belts' equality constraints hold)
    assert qvel[robot.left_dofs[0]] == qvel[robot.left_dofs[1]] and qvel[robot.right_dofs[0]] == qvel[robot.right_dofs[1]]


def _spin(mu: float, *, rate: float = 1.5, duration: float = 1.6, settle: float = 0.8) -> tuple[float, float]:
    """Turn in place on a floor of friction mu with per-side speed PI to the diff-drive rates of ``rate``
    [rad/s]: (measured chi, mean side torque [N m]) after ``settle`` [s]."""
    robot = SkidSteerDiffDriveModel()
    world = build_world(robot, Pose(0.0, 0.0, 0.0), timestep=0.001, surface=Surface(friction=mu))
    model, data = world.model, world.data
    p = robot.params
    target = np.array([-1.0, 1.0]) * rate * p.b / p.r
    integral = np.zeros(2)
    omegas, rates, torques = [], [], []
    for i in range(round(duration / 0.001)):
        mujoco.mj_step1(model, data)
        error = target - robot.actuator_rates(data.qvel)
        tau = np.clip(4.0 * error + 40.0 * integral, -12.0, 12.0)
        integral += error * 0.001
        data.ctrl[:] = tau
        if i * 0.001 >= settle:
            assert data.ncon == 4  # every tyre stays on the floor while it slides
            omegas.append(data.qvel[robot.free_dof + 5])
            rates.append(np.diff(robot.actuator_rates(data.qvel))[0])
            torques.append(np.mean(np.abs(tau)))
        mujoco.mj_step2(model, data)
    return p.r * np.mean(rates) / (2.0 * p.b * np.mean(omegas)), float(np.mean(torques))


def test_turning_in_place_needs_a_torque_that_grows_with_mu_n_times_the_lever():
    """Each wheel slides across at x_i omega and along at (chi - 1) b omega; isotropic Coulomb
    friction then balances the yaw moment at chi = 1 + (a/b)^2, and each side's motor must supply
    2 r mu N a / sqrt(a^2 + b^2) (N = m g / 4, docs/skidsteer.md). MuJoCo's contact solver gives both."""
    m, r, a, b = 16.5, 0.098, 0.131, 0.188
    N = m * GRAVITY / 4.0
    lever = 2.0 * r * a / math.hypot(a, b)  # side torque per unit mu N [m]
    results = {mu: _spin(mu) for mu in (0.3, 0.8)}
    for mu, (chi, torque) in results.items():
        assert torque == pytest.approx(lever * mu * N, rel=0.05), mu
        # chi >= 1 measured: the robot turns chi times slower than the differential drive would
        assert chi == pytest.approx(1.0 + (a / b) ** 2, rel=0.01), mu
        assert chi == pytest.approx(MEASURED_CHI, rel=0.01) and chi > 1.4
    # the torque scales with mu (not a constant offset)
    assert results[0.8][1] / results[0.3][1] == pytest.approx(0.8 / 0.3, rel=0.03)


def test_friction_term_is_kozlowski_and_pazderskis_resistive_moment_for_the_diff_drive_model():
    robot = build_world(SkidSteerDiffDriveModel(), Pose(0.0, 0.0, 0.0), timestep=0.001).robot
    J, N, _ = robot.contact_slip_map()
    p = robot.params
    assert N.sum() == pytest.approx(p.m * GRAVITY)
    for omega in (0.5, -2.0):
        Q = friction_force(J, N, 0.4, np.array([0.3, omega]), 1e-9)
        # -sum mu N_i |x_i| sign(omega) = -mu m g a sign(omega); nothing on v
        assert Q == pytest.approx([0.0, -0.4 * p.m * GRAVITY * p.a * math.copysign(1.0, omega)], rel=1e-6)
    assert friction_force(J, N, 0.4, np.array([0.3, 0.0]), 0.003) == pytest.approx([0.0, 0.0])
    # with the ICR model the longitudinal slip (chi - 1) b omega adds to it
    icr = build_world(SkidSteer(), Pose(0.0, 0.0, 0.0), timestep=0.001).robot
    J, N, _ = icr.contact_slip_map()
    Q = friction_force(J, N, 0.4, np.array([0.0, 1.0]), 1e-9)
    q = icr.params
    assert Q[1] == pytest.approx(-0.4 * q.m * GRAVITY * math.hypot(q.a, (q.chi - 1.0) * q.b))


# ----- the floor friction (scenario key ``surface``) ---------------------------------------------------
def _tyre_friction(surface: Surface | None) -> list[float]:
    world = build_world(SkidSteer(), Pose(0.0, 0.0, 0.0), timestep=0.001, surface=surface)
    mujoco.mj_step(world.model, world.data)
    return [float(c.friction[0]) for c in world.data.contact[: world.data.ncon]]


def test_surface_friction_governs_the_tyres_contacts():
    assert _tyre_friction(None) == [1.0] * 4  # the tyres' own (priority 1 over the floor)
    assert _tyre_friction(Surface(friction=0.3)) == [0.3] * 4
    assert _tyre_friction(Surface(friction=1.7)) == [1.7] * 4


def test_a_surface_of_the_tyres_own_friction_changes_nothing():
    """Without ``surface`` existing scenarios are unchanged; with friction 1.0 (the tyres' own) the
    contacts are the same too, so the trajectories are bit-identical (the caster stays frictionless)."""
    plain = wmrsim.load_scenario("parking", overrides=["duration=1.0"])
    same = wmrsim.load_scenario("parking", overrides=["duration=1.0", "surface={friction: 1.0}"])
    slippery = wmrsim.load_scenario("parking", overrides=["duration=1.0", "surface={friction: 0.05}"])
    a, _ = simulate(plain, plain.starts[1])
    b, _ = simulate(same, same.starts[1])
    c, _ = simulate(slippery, slippery.starts[1])
    np.testing.assert_array_equal(a.qpos, b.qpos)
    np.testing.assert_array_equal(a.inputs, b.inputs)
    assert np.abs(a.qpos - c.qpos).max() > 1e-3  # a floor of 0.05 really is slippery


@pytest.mark.parametrize(("value", "expected"), [
    ("{friction: -0.2}", "surface.friction: got -0.2: Input should be greater than 0"),
    ("{friction: 0.5, patch: 1}", "surface.patch: unknown key"),
    ("0.4", "surface: got 0.4: Input should be a valid dictionary"),
    ("{friction: .inf}", "surface.friction"),
])
def test_a_bad_surface_names_the_key_and_what_was_expected(value, expected, capsys):
    with pytest.raises(ScenarioError, match=None) as err:
        wmrsim.load_scenario("skid_turn_in_place", overrides=[f"surface={value}"])
    assert expected in str(err.value) and "skid_turn_in_place.yaml" in str(err.value)
    assert main(["run", "skid_turn_in_place", "--set", f"surface={value}"]) == 2
    assert expected in capsys.readouterr().err


def test_a_surface_sets_the_tyres_grip_and_leaves_a_balls_contact_alone():
    """The surface acts through the robot's tyres (priority over the floor), so the goalkeeper's
    ball, which keeps contact parameters of its own, rolls on the same floor as before."""
    plain = wmrsim.load_scenario("goalkeeper_shots")
    icy = wmrsim.load_scenario("goalkeeper_shots", overrides=["surface={friction: 0.3}"])
    frictions = []
    for scenario in (plain, icy):
        task = make_task(scenario)
        robot = ROBOTS.get(scenario.robot)()
        world = build_world(robot, scenario.starts[0], timestep=scenario.timestep, decorate=task.decorate,
                            initialize=task.initialize, surface=scenario.surface)
        frictions.append(world.model.geom_friction.copy())
    changed = np.flatnonzero(np.any(frictions[0] != frictions[1], axis=1))
    tyres = [world.model.geom(robot.prefix + name).id for name in robot.tyres]
    assert sorted(changed) == sorted(tyres) and np.all(frictions[1][tyres, 0] == 0.3)


def test_the_friction_loop_is_refused_for_a_robot_that_assumes_rolling():
    with pytest.raises(ScenarioError, match="inner_loop.type: 'computed_torque_friction' needs a robot with a slip model"):
        wmrsim.load_scenario("parking", overrides=["inner_loop={type: computed_torque_friction}"])


# ----- the closed loop -------------------------------------------------------------------------------
def _omega_error(inner_loop: str, mu: float) -> float:
    scenario = wmrsim.load_scenario("skid_turn_in_place", overrides=[
        f"inner_loop={inner_loop}", f"surface={{friction: {mu}}}", "duration=3.0"])
    traj, diverged = simulate(scenario, scenario.starts[0])
    assert diverged is None
    return float(np.sqrt(np.mean((traj.omega - traj.omega_cmd) ** 2)))


def test_friction_aware_computed_torque_beats_plain_computed_torque_on_the_slippery_floor():
    """The plain loop does not know the floor's mu N a resistive moment: it lags the turn by
    ~moment / (Mbar K_c); the friction term feeds it forward."""
    plain = _omega_error("{type: computed_torque}", 0.3)
    aware = _omega_error("{type: computed_torque_friction}", 0.3)
    assert plain > 0.2  # rad/s RMS: the turn (peak 1.26 rad/s) lags badly
    assert aware < plain / 5.0
    # the loop that assumes a wrong floor (mu 1.0 on a 0.3 floor) overshoots instead
    wrong = _omega_error("{type: computed_torque_friction, mu: 1.0}", 0.3)
    assert wrong > 2.0 * aware


def test_open_loop_turns_with_the_diff_drive_model_fall_short_by_chi():
    """Wheel-speed loops turn omega into side rates through the robot's kinematic model: with chi = 1 the
    robot turns 1/chi of the planned quarter turn; with b_eff = chi b it lands on it."""
    icr = wmrsim.run(wmrsim.load_scenario("skid_turn_in_place_slippery"))
    naive = wmrsim.run(wmrsim.load_scenario("skid_turn_in_place_slippery", overrides=["robot=skidsteer_diffdrive_model"]))
    assert icr.passed and icr.metrics["final_heading_error"] < 0.05
    assert not naive.passed
    assert naive.metrics["final_heading_error"] == pytest.approx((math.pi / 2.0) * (1.0 - 1.0 / MEASURED_CHI), rel=0.1)
