"""polar_pose and go_to_point: the textbook laws, the direction rule, the terminal phase, limits."""

from __future__ import annotations

import math

import pytest

from wmrsim.controllers import CONTROLLERS, ControllerContext, Observation
from wmrsim.kinematics import Pose, Twist, integrate_unicycle, polar_pose
from wmrsim.limits import CommandLimits

GOAL = Pose(0.0, 0.0, 0.0)


def _controller(start: Pose, **params):
    cls = CONTROLLERS.get("polar_pose")
    ctrl = cls(cls.Params(**params))
    ctrl.reset(ControllerContext(limits=CommandLimits(), start=start, goal=GOAL))
    return ctrl


def _command(ctrl, pose: Pose) -> Twist:
    return ctrl.command(Observation(t=0.0, pose=pose, twist=Twist(0, 0), goal=GOAL), 0.0)


def test_forward_law_is_the_seed_formula():
    start = Pose(-1.0, 0.5, 0.3)
    ctrl = _controller(start)
    polar = polar_pose(start, GOAL)
    assert abs(polar.alpha) < math.pi / 2  # alpha in I1: forward
    v, omega = _command(ctrl, start)
    assert v == pytest.approx(3.0 * polar.rho)
    assert omega == pytest.approx(8.0 * polar.alpha - 1.5 * polar.beta)


def test_goal_behind_selects_backward_mode_and_nothing_jumps_at_pi():
    """Facing straight away from the goal: alpha = +-pi, drive backward with alpha = 0."""
    start = Pose(1.8, 0.0, 0.0)
    ctrl = _controller(start)
    assert ctrl.direction == -1.0
    assert _command(ctrl, start) == pytest.approx((-3.0 * 1.8, 0.0))
    # y = +-1e-12 puts the forward-mode alpha at +pi or -pi; the backward command is continuous
    above = _command(ctrl, Pose(1.8, 1e-12, 0.0))
    below = _command(ctrl, Pose(1.8, -1e-12, 0.0))
    assert above == pytest.approx(below, abs=1e-9)


def test_tie_at_the_interval_edge_goes_forward_whatever_the_sign_of_zero():
    # goal exactly to the robot's side: alpha = +-pi/2
    for y in (1.0, -1.0):
        assert _controller(Pose(0.0, y, 0.0)).direction == 1.0
    # at (0, 1) the goal bears -pi/2 - theta: theta < 0 moves alpha into I1, theta > 0 out of it
    assert _controller(Pose(0.0, 1.0, -1e-6)).direction == 1.0
    assert _controller(Pose(0.0, 1.0, 1e-3)).direction == -1.0


@pytest.mark.parametrize("start", [Pose(1.8, 0.0, 0.0), Pose(0.0, 1.8, math.pi), Pose(-1.2728, -1.2728, 0.7854)])
def test_kinematic_closed_loop_converges_without_reversing(start):
    """Siegwart & Nourbakhsh: v keeps one sign during the whole manoeuvre and (rho, alpha, beta) -> 0."""
    ctrl = _controller(start)
    pose, dt = start, 0.001
    signs = set()
    for _ in range(12000):
        v, omega = _command(ctrl, pose)
        if abs(v) > 1e-9:
            signs.add(math.copysign(1.0, v))
        pose = integrate_unicycle(pose, v, omega, dt)
    # the terminal phase (rho < rho_terminal = 5 mm) fixes heading and along-track error only
    assert math.hypot(pose.x, pose.y) < 0.005
    assert abs(pose.theta) < 1e-4
    assert len(signs) == 1


def test_terminal_phase_latches_and_regulates_heading():
    ctrl = _controller(Pose(-1.0, 0.0, 0.0), rho_terminal=0.01, k_heading=2.0)
    near = Pose(-0.004, 0.001, 0.2)
    v, omega = _command(ctrl, near)
    assert ctrl.terminal
    assert omega == pytest.approx(2.0 * -0.2)
    assert v == pytest.approx(3.0 * (math.cos(0.2) * 0.004 - math.sin(0.2) * 0.001))
    _command(ctrl, Pose(-0.015, 0.0, 0.0))  # within 2 rho_terminal: still latched
    assert ctrl.terminal
    _command(ctrl, Pose(-0.03, 0.0, 0.0))
    assert not ctrl.terminal


@pytest.mark.parametrize(
    "gains, condition",
    [
        ({"k_rho": -1.0}, "k_rho > 0"),
        ({"k_beta": 0.5}, "k_beta < 0"),
        ({"k_alpha": 2.0}, "k_alpha - k_rho > 0"),
    ],
)
def test_unstable_gains_name_the_condition(gains, condition):
    params = CONTROLLERS.get("polar_pose").Params(**gains)
    broken = params.violated_conditions()
    assert len(broken) == 1 and broken[0].startswith(condition)


def test_saturation_keeps_curvature_and_rate_limit_bounds_change():
    limits = CommandLimits(v_max=0.5, omega_max=1.0, a_max=0.8, alpha_max=2.0)
    for twist in [Twist(2.0, 1.0), Twist(-0.4, 3.0), Twist(0.3, -0.2)]:
        limited = limits.saturate(twist)
        assert abs(limited.v) <= 0.5 + 1e-12 and abs(limited.omega) <= 1.0 + 1e-12
        assert limited.v * twist.omega == pytest.approx(limited.omega * twist.v)  # same curvature
        assert math.copysign(1, limited.v) == math.copysign(1, twist.v)
    assert limits.saturate(Twist(0.3, -0.2)) == (0.3, -0.2)
    step = limits.rate_limit(Twist(0.5, 1.0), Twist(0.0, 0.0), 0.01)
    assert abs(step.v) <= 0.008 + 1e-12 and abs(step.omega) <= 0.02 + 1e-12
    assert step.omega / step.v == pytest.approx(2.0)  # moves straight toward the target


def test_go_to_point_reaches_the_point():
    cls = CONTROLLERS.get("go_to_point")
    ctrl = cls()
    goal = Pose(1.0, -2.0, 0.0)
    ctrl.reset(ControllerContext(limits=CommandLimits(), start=Pose(0, 0, 0), goal=goal))
    pose = Pose(0.0, 0.0, 2.0)
    for _ in range(30000):
        v, omega = ctrl.command(Observation(0.0, pose, Twist(0, 0), goal=goal), 0.0)
        pose = integrate_unicycle(pose, v, omega, 0.001)
    assert math.hypot(pose.x - goal.x, pose.y - goal.y) <= 0.005 + 1e-6


def test_command_shaper_holds_first_order_and_reports_its_slope():
    """A new target is reached one control period later along a straight ramp; dv_c/dt is its slope."""
    from wmrsim.limits import CommandShaper

    shaper = CommandShaper(CommandLimits(v_max=1.0, omega_max=2.0, a_max=100.0, alpha_max=100.0),
                           steps_per_update=10, dt=0.001)
    shaper.set_target(Twist(0.05, -0.1))
    rates = [shaper.step() for _ in range(10)]
    assert shaper.command == pytest.approx((0.05, -0.1))
    for rate in rates:  # 0.05 m/s over 10 ms: 5 m/s^2 every step, no spike
        assert rate == pytest.approx((5.0, -10.0))
    assert shaper.step() == pytest.approx((0.0, 0.0))  # holds the target after the period
    # an acceleration bound stretches the ramp but keeps it straight in the (v, omega) plane
    slow = CommandShaper(CommandLimits(a_max=1.0, alpha_max=100.0), steps_per_update=10, dt=0.001)
    slow.set_target(Twist(0.05, -0.1))
    for _ in range(10):
        slow.step()
    assert slow.command.v == pytest.approx(0.01) and slow.command.omega == pytest.approx(-0.02)
