"""Kinematics against a worked open-loop example and analytic geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmrsim.kinematics import (
    Pose,
    constraint_matrix,
    integrate_unicycle,
    polar_pose,
    selection_matrix,
    twist_to_wheels,
    wheels_to_twist,
    wrap_angle,
)


def test_seed001_open_loop_exercise():
    """A textbook open-loop exercise: r = 1, wheels d = 0.5 apart (b = 0.25)."""
    r, b = 1.0, 0.25
    profile = [  # (duration, w_left, w_right) read off the exercise's figure
        (0.5, -math.pi / 2, math.pi / 2),
        (0.5, math.pi / 4, math.pi / 4),
        (1.0, 0.0, -math.pi / 4),
    ]
    expected = [(0.0, 0.0, math.pi), (-math.pi / 8, 0.0, math.pi), (0.25 - math.pi / 8, -0.25, math.pi / 2)]
    pose = Pose(0.0, 0.0, 0.0)
    for (duration, wl, wr), want in zip(profile, expected):
        v, omega = wheels_to_twist(wl, wr, r=r, b=b)
        pose = integrate_unicycle(pose, v, omega, duration)
        assert pose.x == pytest.approx(want[0], abs=1e-12)
        assert pose.y == pytest.approx(want[1], abs=1e-12)
        assert abs(wrap_angle(pose.theta - want[2])) < 1e-12


def test_seed001_rotation_rate():
    # omega = r (wR - wL) / d = (pi/2 + pi/2) / 0.5 = 2 pi
    assert wheels_to_twist(-math.pi / 2, math.pi / 2, r=1.0, b=0.25).omega == pytest.approx(2 * math.pi)


@pytest.mark.parametrize("v, omega", [(0.5, 0.25), (-0.3, 1.2), (1.0, -0.4)])
def test_constant_twist_traces_circle_of_radius_v_over_omega(v, omega):
    radius = v / omega
    pose = Pose(0.3, -0.2, 0.7)
    centre = np.array([pose.x - radius * math.sin(pose.theta), pose.y + radius * math.cos(pose.theta)])
    for _ in range(500):
        pose = integrate_unicycle(pose, v, omega, 0.013)
        assert np.hypot(pose.x - centre[0], pose.y - centre[1]) == pytest.approx(abs(radius), rel=1e-12)


def test_exact_arc_matches_fine_euler_integration():
    pose = exact = Pose(0.0, 0.0, 0.2)
    v, omega, dt, n = 0.8, 0.9, 2.0, 200000
    exact = integrate_unicycle(exact, v, omega, dt)
    x, y, th = pose
    h = dt / n
    for _ in range(n):
        x += v * math.cos(th + omega * h / 2) * h
        y += v * math.sin(th + omega * h / 2) * h
        th += omega * h
    assert (exact.x, exact.y) == pytest.approx((x, y), abs=1e-9)


def test_straight_line_through_zero_omega_is_continuous():
    a = integrate_unicycle(Pose(0, 0, 0.3), 1.0, 1e-12, 1.0)
    b = integrate_unicycle(Pose(0, 0, 0.3), 1.0, 1e-6, 1.0)
    assert (a.x, a.y) == pytest.approx((b.x, b.y), abs=1e-6)
    assert a.x == pytest.approx(math.cos(0.3), abs=1e-9)


@pytest.mark.parametrize("d", [0.0, 0.05, -0.3])
def test_constraint_annihilates_selection(d):
    """A(q) S(q) = 0 (the Pfaffian constraint and the kinematic model) at many headings."""
    for theta in np.linspace(-math.pi, math.pi, 37):
        assert np.abs(constraint_matrix(theta, d=d) @ selection_matrix(theta, d=d)).max() < 1e-15


def test_wheel_maps_are_inverse():
    wl, wr = twist_to_wheels(0.7, -1.3, r=0.0975, b=0.19)
    assert wheels_to_twist(wl, wr, r=0.0975, b=0.19) == pytest.approx((0.7, -1.3))


def test_wrap_angle_range():
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-3 * math.pi / 2) == pytest.approx(math.pi / 2)
    assert wrap_angle(2 * math.pi + 0.1) == pytest.approx(0.1)


def test_polar_pose_seed000_definitions():
    # robot at (-1, -1) facing +x, goal at the origin with heading 0
    polar = polar_pose(Pose(-1.0, -1.0, 0.0), Pose(0.0, 0.0, 0.0))
    assert polar.rho == pytest.approx(math.sqrt(2))
    assert polar.alpha == pytest.approx(math.pi / 4)  # alpha = -theta + atan2(dy, dx)
    assert polar.beta == pytest.approx(-math.pi / 4)  # beta = -theta - alpha
    # invariance: rotating and translating robot and goal together changes nothing
    shifted = polar_pose(Pose(2.0, 3.0 - math.sqrt(2), math.pi / 4), Pose(2.0, 3.0, math.pi / 4))
    assert shifted == pytest.approx(polar)
