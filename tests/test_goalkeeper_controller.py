"""Indiveri's goalkeeper law: the sign of the u sin(alpha) / r term, the series at alpha = pi/2,
V non-increasing on the kinematic plant, and a controller that never reads the global pose."""

from __future__ import annotations

import math

import numpy as np
import pytest

import wmrsim
from wmrsim import runner
from wmrsim.controllers import CONTROLLERS, ControllerContext, Observation
from wmrsim.controllers.goalkeeper import Goalkeeper, GoalkeeperParams, cos_over_offset, indiveri_omega, lyapunov
from wmrsim.kinematics import Pose, Twist, wrap_angle
from wmrsim.limits import CommandLimits
from wmrsim.scenario import Plant, ScenarioError
from wmrsim.tasks.goalkeeper import GoalkeeperReading, reading_from_poses

GOAL = np.zeros(2)


def polar_rates(u: float, omega: float, r: float, alpha: float) -> tuple[float, float]:
    """r' = u cos(alpha), alpha' = omega - (u / r) sin(alpha): the notes' polar kinematics."""
    return u * math.cos(alpha), omega - (u / r) * math.sin(alpha)


def v_dot(u: float, omega: float, r: float, alpha: float, *, d: float, h: float) -> float:
    r_dot, alpha_dot = polar_rates(u, omega, r, alpha)
    return -h * (d - r) * r_dot - (math.pi / 2.0 - alpha) * alpha_dot


def test_the_plus_sign_gives_dv_dt_minus_gamma_offset_squared_and_the_minus_sign_does_not():
    rng = np.random.default_rng(4)
    d, gamma, h = 1.5, 0.5, 2.17
    worst_minus = 0.0
    for _ in range(200):
        r, alpha, u = rng.uniform(0.2, 5.0), rng.uniform(-math.pi / 2 + 0.05, 3 * math.pi / 2 - 0.05), rng.uniform(-1, 1)
        alpha = wrap_angle(alpha)
        e = wrap_angle(math.pi / 2 - alpha)
        # V' with (pi/2 - alpha) taken unwrapped as the notes do: alpha in (-pi/2, 3pi/2) keeps e = pi/2 - alpha
        alpha_n = math.pi / 2 - e
        omega = indiveri_omega(u, r, alpha_n, d=d, gamma=gamma, h=h)
        assert v_dot(u, omega, r, alpha_n, d=d, h=h) == pytest.approx(-gamma * e * e, abs=1e-12)
        minus = omega - 2.0 * (u / r) * math.sin(alpha_n)  # the notes' second page: -(u/r) sin(alpha)
        worst_minus = max(worst_minus, abs(v_dot(u, minus, r, alpha_n, d=d, h=h) + gamma * e * e))
    assert worst_minus > 0.1  # the other sign leaves -2 (pi/2 - alpha)(u/r) sin(alpha) in V'


def test_cos_over_offset_is_one_at_pi_over_2_and_smooth_across_the_series_band():
    assert cos_over_offset(math.pi / 2) == 1.0
    for e in (1e-2, 3e-3, 1.0001e-3, 0.9999e-3, 5e-4, 1e-7, -1e-7, -0.9999e-3, -2e-3, 0.5, 2.0, -3.0):
        alpha = math.pi / 2 - e
        assert math.isfinite(cos_over_offset(alpha))
        assert cos_over_offset(alpha) == pytest.approx(math.sin(e) / e, rel=1e-15, abs=1e-16)
    # omega is continuous at alpha = pi/2, where it is u/r - h u (d - r) (the notes print + h u (d - r))
    u, r, d, h = 0.4, 1.2, 1.5, 2.17
    limit = u / r - h * u * (d - r)
    assert indiveri_omega(u, r, math.pi / 2, d=d, gamma=0.5, h=h) == pytest.approx(limit, rel=1e-15)
    assert indiveri_omega(u, r, math.pi / 2 - 1e-9, d=d, gamma=0.5, h=h) == pytest.approx(limit, rel=1e-8)


def _closed_loop_rhs(state: np.ndarray, t: float, law) -> np.ndarray:
    x, y, th = state
    u, omega = law(Pose(x, y, th), t)
    return np.array([u * math.cos(th), u * math.sin(th), omega])


def _rk4(law, pose: Pose, *, dt: float, steps: int) -> np.ndarray:
    out = np.empty((steps + 1, 3))
    out[0] = pose
    s = np.asarray(pose, dtype=float)
    for i in range(steps):
        t = i * dt
        k1 = _closed_loop_rhs(s, t, law)
        k2 = _closed_loop_rhs(s + 0.5 * dt * k1, t + 0.5 * dt, law)
        k3 = _closed_loop_rhs(s + 0.5 * dt * k2, t + 0.5 * dt, law)
        k4 = _closed_loop_rhs(s + dt * k3, t + dt, law)
        s = s + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out[i + 1] = s
    return out


@pytest.mark.parametrize("u_law", ["sine", "constant"])
def test_v_never_increases_from_20_random_starts_on_the_kinematic_plant(u_law):
    """Continuous closed loop (RK4, 2 ms): V non-increasing, and dV/dt = -gamma (pi/2 - alpha)^2."""
    d, gamma, h = 1.5, 0.5, 2.17
    params = GoalkeeperParams(gamma=gamma, h=h, d=d, u_law=u_law, u0=0.35, u_max=0.5, f=0.4)
    controller = Goalkeeper(params)
    controller.reset(ControllerContext(limits=CommandLimits(), start=Pose(0, 0, 0)))
    rng = np.random.default_rng(2002)
    dt, steps = 0.002, 4000

    def law(pose: Pose, t: float) -> tuple[float, float]:
        obs = Observation(t=t, pose=None, twist=Twist(0.0, 0.0), reference=reading_from_poses(pose, GOAL, None, d))
        return controller.command(obs, t)

    for _ in range(20):
        r0, theta0, phi0 = rng.uniform(0.5, 4.0), rng.uniform(-math.pi, math.pi), rng.uniform(-math.pi, math.pi)
        states = _rk4(law, Pose(r0 * math.cos(theta0), r0 * math.sin(theta0), phi0), dt=dt, steps=steps)
        readings = [reading_from_poses(Pose(*s), GOAL, None, d) for s in states]
        V = np.array([lyapunov(rd.r, rd.alpha, d=d, h=h) for rd in readings])
        e = np.array([wrap_angle(math.pi / 2 - rd.alpha) for rd in readings])
        assert np.all(np.diff(V) <= 1e-9), f"V increased by {np.max(np.diff(V)):.3g}"
        dV = (V[2:] - V[:-2]) / (2 * dt)
        np.testing.assert_allclose(dV, -gamma * e[1:-1] ** 2, atol=2e-5)
        assert V[-1] < V[0]


class BlindObservation:
    """An Observation whose pose cannot be read: a controller that touches it raises."""

    def __init__(self, t, pose, twist, goal=None, reference=None, lateral_velocity=0.0):
        self.t, self.twist, self.goal, self.reference = t, twist, goal, reference
        self.lateral_velocity = lateral_velocity  # body-frame, not a global pose

    @property
    def pose(self):
        raise AssertionError("the controller read obs.pose (global self-localization)")


def test_the_goalkeeper_never_reads_the_global_pose(monkeypatch):
    monkeypatch.setattr(runner, "Observation", BlindObservation)
    for name in ("goalkeeper_arc", "goalkeeper_shots"):
        scenario = wmrsim.load_scenario(name, overrides=["duration=2.0", "task.transient=0.0"])
        traj, diverged = runner.simulate(scenario, scenario.starts[-1], plant=Plant.kinematic, case=len(scenario.starts) - 1)
        assert diverged is None and np.ptp(traj.x) + np.ptp(traj.y) > 0.05  # it ran and moved


def test_the_blind_observation_catches_a_controller_that_reads_the_pose(monkeypatch):
    monkeypatch.setattr(runner, "Observation", BlindObservation)
    scenario = wmrsim.load_scenario("parking", overrides=["duration=0.5"])  # polar_pose reads obs.pose
    with pytest.raises(AssertionError, match="obs.pose"):
        runner.simulate(scenario, scenario.starts[0], plant=Plant.kinematic)


def test_ball_law_stops_in_front_of_the_ball_and_keeps_a_floor_off_the_arc():
    params = GoalkeeperParams(d=1.5, u_max=0.8, k_s=2.0, u_floor=0.1, band=0.03)
    controller = CONTROLLERS.get("goalkeeper")(params)
    controller.reset(ControllerContext(limits=CommandLimits(), start=Pose(0, 0, 0)))
    on_arc = Pose(1.5, 0.0, math.pi / 2)  # on the arc, heading counter-clockwise
    ball_ahead = np.array([3.0 * math.cos(0.3), 3.0 * math.sin(0.3)])  # 0.3 rad counter-clockwise
    reading = reading_from_poses(on_arc, GOAL, ball_ahead, 1.5)
    assert reading.ball_angle_at_goal() == pytest.approx(0.3, abs=1e-12)
    assert controller.speed(Observation(0.0, None, Twist(0, 0), reference=reading), 0.0, 1.5) == pytest.approx(0.8)
    in_front = reading_from_poses(on_arc, GOAL, np.array([4.0, 0.0]), 1.5)
    assert controller.speed(Observation(0.0, None, Twist(0, 0), reference=in_front), 0.0, 1.5) == pytest.approx(0.0, abs=1e-12)
    off_arc = reading_from_poses(Pose(1.0, 0.0, math.pi / 2), GOAL, np.array([4.0, 0.0]), 1.5)
    assert controller.speed(Observation(0.0, None, Twist(0, 0), reference=off_arc), 0.0, 1.5) == pytest.approx(0.1)
    behind = reading_from_poses(on_arc, GOAL, np.array([3.0 * math.cos(-0.01), 3.0 * math.sin(-0.01)]), 1.5)
    assert controller.speed(Observation(0.0, None, Twist(0, 0), reference=behind), 0.0, 1.5) == pytest.approx(-0.03)  # on the band: no floor


def test_per_case_parameters_are_validated_and_picked_by_case():
    params = GoalkeeperParams(cases=({"h": 1.2, "u_law": "constant"}, {"u_max": 0.3}))
    assert params.for_case(0).h == 1.2 and params.for_case(0).u_law == "constant"
    assert params.for_case(1).h == params.h and params.for_case(1).u_max == 0.3
    with pytest.raises(ScenarioError, match=r"controller.cases.*cases\[0\].*u_max"):
        wmrsim.load_scenario("goalkeeper_arc", overrides=["controller.cases=[{u_max: -1}, {}]"])
    with pytest.raises(ScenarioError, match=r"h > 0.*cases\[1\]"):
        wmrsim.load_scenario("goalkeeper_arc", overrides=["controller.cases=[{}, {h: -1}]"])


def test_reading_matches_the_notes_convention():
    # robot on the +y axis at r = 2, heading at the goal: alpha = pi (case 1 of the notes)
    reading = reading_from_poses(Pose(0.0, 2.0, -math.pi / 2), GOAL, np.array([1.0, 2.0]), 1.5)
    assert reading.r == pytest.approx(2.0)
    assert abs(wrap_angle(reading.alpha - math.pi)) < 1e-12
    assert reading.ball_bearing == pytest.approx(math.pi / 2)  # ball to the robot's left
    assert reading.ball_range == pytest.approx(1.0)
    assert isinstance(reading, GoalkeeperReading)
