"""Chained-form coordinates (Murray & Sastry 1993) and goal-frame poses: pure kinematics."""

import math

import numpy as np
import pytest

from wmrsim.kinematics import (
    Pose,
    Twist,
    chained_form,
    chained_form_inverse,
    chained_inputs_to_twist,
    integrate_unicycle,
    pose_in_frame,
    twist_to_chained_inputs,
)

RNG = np.random.default_rng(3)
POSES = [Pose(*p) for p in zip(RNG.uniform(-2, 2, 8), RNG.uniform(-2, 2, 8), RNG.uniform(-3.1, 3.1, 8))]


@pytest.mark.parametrize("pose", POSES)
def test_inverse_round_trip(pose):
    back = chained_form_inverse(chained_form(pose))
    assert np.allclose(back, pose, atol=1e-12)


def test_eq51_values():
    # theta = pi/2: eta1 = y, eta3 = x
    assert np.allclose(chained_form(Pose(0.3, -0.7, math.pi / 2)), (-0.7, math.pi / 2, 0.3), atol=1e-15)
    assert np.allclose(chained_form(Pose(0.3, -0.7, 0.0)), (0.3, 0.0, 0.7), atol=1e-15)


@pytest.mark.parametrize("pose", POSES[:4])
def test_unicycle_motion_is_the_chained_form(pose):
    """d(eta)/dt along q' = S(q) (v, omega) equals (v1, v2, eta1 v2), the chained form."""
    twist = Twist(0.37, -0.81)
    h = 1e-6
    ahead = np.array(chained_form(integrate_unicycle(pose, twist.v, twist.omega, h)))
    behind = np.array(chained_form(integrate_unicycle(pose, twist.v, twist.omega, -h)))
    rate = (ahead - behind) / (2 * h)
    eta = chained_form(pose)
    v1, v2 = twist_to_chained_inputs(eta, twist)
    assert np.allclose(rate, (v1, v2, eta[0] * v2), atol=1e-7)


def test_chained_inputs_inverse():
    eta = (0.4, -0.2, 0.9)
    twist = chained_inputs_to_twist(eta, *twist_to_chained_inputs(eta, Twist(0.5, 1.5)))
    assert np.allclose(twist, (0.5, 1.5), atol=1e-15)


def test_pose_in_frame():
    frame = Pose(1.0, 2.0, math.pi / 2)
    assert np.allclose(pose_in_frame(frame, frame), (0, 0, 0), atol=1e-15)
    # 0.5 m ahead of the frame along its heading (+y), turned 0.3 rad further
    ahead = pose_in_frame(Pose(1.0, 2.5, math.pi / 2 + 0.3), frame)
    assert np.allclose(ahead, (0.5, 0.0, 0.3), atol=1e-15)
    # left of the frame is +y in its coordinates
    assert np.allclose(pose_in_frame(Pose(0.0, 2.0, 0.0), frame), (0.0, 1.0, -math.pi / 2), atol=1e-15)
