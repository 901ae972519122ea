"""Pure kinematics of wheeled mobile robots: no MuJoCo, no state.

Conventions (DESIGN.md): pose q = (x, y, theta) of the reference point P (axle midpoint for the
differential drive), pseudo-velocity (v, omega) in m/s and rad/s, angles wrapped to (-pi, pi],
wheels ordered (left, right), a positive wheel rate rolls the robot forward.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = [
    "Pose",
    "Twist",
    "PolarPose",
    "wrap_angle",
    "wheels_to_twist",
    "twist_to_wheels",
    "selection_matrix",
    "constraint_matrix",
    "integrate_unicycle",
    "polar_pose",
    "pose_error_in_robot_frame",
    "pose_in_frame",
    "chained_form",
    "chained_form_inverse",
    "twist_to_chained_inputs",
    "chained_inputs_to_twist",
    "sinc",
    "ackermann_angles",
    "car_vector_fields",
    "car_constraint_matrix",
    "integrate_car",
    "steering_for_twist",
    "skid_wheels_to_twist",
    "twist_to_skid_wheels",
    "integrate_skid",
]


class Pose(NamedTuple):
    """Planar pose: x [m], y [m], theta [rad] (counter-clockwise from +x)."""

    x: float
    y: float
    theta: float


class Twist(NamedTuple):
    """Pseudo-velocity: forward speed v [m/s] of P and yaw rate omega [rad/s]."""

    v: float
    omega: float


class PolarPose(NamedTuple):
    """Polar coordinates of the goal seen from the robot (Aicardi et al. 1995; Siegwart & Nourbakhsh, ch. 3).

    rho [m]: distance to the goal; alpha [rad]: bearing of the goal from the robot's x_R axis;
    beta [rad]: -theta - alpha measured relative to the goal heading.
    """

    rho: float
    alpha: float
    beta: float


def wrap_angle(angle: float) -> float:
    """Wrap an angle [rad] to (-pi, pi]; -pi itself maps to +pi."""
    wrapped = math.remainder(angle, 2.0 * math.pi)  # in [-pi, pi]
    return math.pi if wrapped <= -math.pi else wrapped


def sinc(x: float) -> float:
    """sin(x) / x, with its limit 1 at x = 0 (a Taylor series below |x| = 1e-4, exact to rounding)."""
    if abs(x) < 1e-4:
        return 1.0 - x * x / 6.0
    return math.sin(x) / x


def wheels_to_twist(w_left: float, w_right: float, *, r: float, b: float) -> Twist:
    """Differential drive forward kinematics: v = r(wR + wL)/2, omega = r(wR - wL)/(2b).

    w_left, w_right [rad/s] wheel rates; r [m] wheel radius; b [m] half track (d = 2b is the distance between the wheels;
    Siegwart & Nourbakhsh, "Introduction to Autonomous Mobile Robots", ch. 3, kinematic models).
    """
    return Twist(r * (w_right + w_left) / 2.0, r * (w_right - w_left) / (2.0 * b))


def twist_to_wheels(v: float, omega: float, *, r: float, b: float) -> tuple[float, float]:
    """Inverse of :func:`wheels_to_twist`: wheel rates (left, right) [rad/s]."""
    return ((v - b * omega) / r, (v + b * omega) / r)


def selection_matrix(theta: float, *, d: float = 0.0) -> np.ndarray:
    """S(q) of the kinematic model: q_dot = S(q) (v, omega) for a point C at distance d ahead of P.

    Siciliano et al., "Robotics: Modelling, Planning and Control", ch. 11, "Kinematic model"; Fierro & Lewis 1997.

    With d = 0 (wmrsim's reference point P) this is the unicycle.
    """
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -d * s], [s, d * c], [0.0, 1.0]])


def constraint_matrix(theta: float, *, d: float = 0.0) -> np.ndarray:
    """Pfaffian (nonholonomic) constraint A(q) (a 1x3 row; Siciliano et al., ch. 11): A(q) q_dot = 0, A(q) S(q) = 0."""
    return np.array([[-math.sin(theta), math.cos(theta), -d]])


def unicycle_law(remainder):
    """The exact unicycle step in plain floats, with ``remainder`` standing for ``math.remainder``
    (numba has none; ``wmrsim.compiled`` passes its operation-for-operation copy and compiles the
    same function): ``(x, y, theta, v, omega, dt) -> (x', y', theta')``, see :func:`integrate_unicycle`."""

    def unicycle(x: float, y: float, theta: float, v: float, omega: float, dt: float) -> tuple[float, float, float]:
        dtheta = omega * dt
        if abs(dtheta) < 1e-9:
            # sin(a+h)-sin(a) and cos(a+h)-cos(a) expanded to second order in h
            mid = theta + 0.5 * dtheta
            dx = v * dt * math.cos(mid)
            dy = v * dt * math.sin(mid)
        else:
            radius = v / omega
            dx = radius * (math.sin(theta + dtheta) - math.sin(theta))
            dy = -radius * (math.cos(theta + dtheta) - math.cos(theta))
        wrapped = remainder(theta + dtheta, 2.0 * math.pi)  # wrap_angle
        return x + dx, y + dy, (math.pi if wrapped <= -math.pi else wrapped)

    return unicycle


unicycle = unicycle_law(math.remainder)


def integrate_unicycle(pose: Pose, v: float, omega: float, dt: float) -> Pose:
    """Exact pose after moving dt [s] at constant (v, omega): an arc of radius v/omega.

    Straight line when omega ~ 0 (a second-order series keeps it smooth through omega = 0).
    """
    return Pose(*unicycle(pose[0], pose[1], pose[2], v, omega, dt))


def pose_error_in_robot_frame(pose: Pose, goal: Pose) -> tuple[float, float, float]:
    """Goal minus pose, rotated into the robot frame: (e1, e2, e3), the error posture of Kanayama et al. 1990."""
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    dx, dy = goal.x - pose.x, goal.y - pose.y
    return (c * dx + s * dy, -s * dx + c * dy, wrap_angle(goal.theta - pose.theta))


def polar_pose(pose: Pose, goal: Pose) -> PolarPose:
    """(rho, alpha, beta) of the polar parking law (Aicardi et al. 1995; Siegwart & Nourbakhsh) for any goal heading.

    rho = |goal - P|, alpha = -theta + atan2(dy, dx), beta = -theta - alpha, where theta is measured
    relative to the goal heading (the textbook puts the goal frame at the origin with heading 0).
    """
    dx, dy = goal.x - pose.x, goal.y - pose.y
    rho = math.hypot(dx, dy)
    alpha = wrap_angle(math.atan2(dy, dx) - pose.theta)
    beta = wrap_angle(goal.theta - pose.theta - alpha)
    return PolarPose(rho, alpha, beta)


def pose_in_frame(pose: Pose, frame: Pose) -> Pose:
    """``pose`` expressed in the coordinates of ``frame`` (a pose in the same world frame).

    Position rotated by -frame.theta about the frame's origin; heading wrap(theta - frame.theta).
    """
    c, s = math.cos(frame.theta), math.sin(frame.theta)
    dx, dy = pose.x - frame.x, pose.y - frame.y
    return Pose(c * dx + s * dy, -s * dx + c * dy, wrap_angle(pose.theta - frame.theta))


def chained_form(pose: Pose) -> tuple[float, float, float]:
    """Chained-form coordinates (eta1, eta2, eta3) (Murray & Sastry 1993; Siciliano et al., ch. 11).

    eta1 = x cos(theta) + y sin(theta)   [m]
    eta2 = theta                         [rad]
    eta3 = x sin(theta) - y cos(theta)   [m]

    Along the unicycle q_dot = (v cos(theta), v sin(theta), omega) these obey
    eta1' = v1, eta2' = v2, eta3' = eta1 v2 with v1 = v - eta3 omega, v2 = omega:
      eta1' = v cos^2 + v sin^2 + (-x sin(theta) + y cos(theta)) omega = v - eta3 omega,
      eta3' = v cos sin - v sin cos + (x cos(theta) + y sin(theta)) omega = eta1 omega.
    (The standard chained form z1' = u1, z2' = u2, z3' = z2 u1 with z1 = eta2, z2 = eta1, z3 = eta3.)
    The map is a global diffeomorphism for theta in R; with theta wrapped it jumps at theta = +-pi.
    """
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    return (x * c + y * s, theta, x * s - y * c)


def chained_form_inverse(eta: tuple[float, float, float]) -> Pose:
    """The pose whose chained-form coordinates are ``eta`` (the transpose of eq. 51's rotation):

    x = eta1 cos(eta2) + eta3 sin(eta2), y = eta1 sin(eta2) - eta3 cos(eta2), theta = eta2 (wrapped).
    """
    eta1, eta2, eta3 = eta
    c, s = math.cos(eta2), math.sin(eta2)
    return Pose(eta1 * c + eta3 * s, eta1 * s - eta3 * c, wrap_angle(eta2))


def twist_to_chained_inputs(eta: tuple[float, float, float], twist: Twist) -> tuple[float, float]:
    """Chained-form inputs (v1 [m/s], v2 [rad/s]) = (v - eta3 omega, omega) of the chained form."""
    return (twist.v - eta[2] * twist.omega, twist.omega)


def chained_inputs_to_twist(eta: tuple[float, float, float], v1: float, v2: float) -> Twist:
    """Inverse of :func:`twist_to_chained_inputs`: v = v1 + eta3 v2, omega = v2."""
    return Twist(v1 + eta[2] * v2, v2)


# ----- the kinematic car ----------------------------------------------------------------------
# State (x, y, theta, phi): P is the rear-axle midpoint, L the wheelbase, phi the steering angle of
# the bicycle-equivalent front wheel. Rear-wheel drive (De Luca, Oriolo & Samson, "Feedback control
# of a nonholonomic car-like robot", in Laumond (ed.), Robot Motion Planning and Control, 1998):
#     q_dot = g1(q) v + g2 phi_dot,  g1 = (cos theta, sin theta, tan(phi) / L, 0),  g2 = (0, 0, 0, 1)
# subject to the two sideways (Pfaffian) constraints of the rear and front wheels.


def car_vector_fields(theta: float, phi: float, *, wheelbase: float) -> np.ndarray:
    """(4, 2) matrix [g1 g2] of the kinematic car: (x, y, theta, phi)' = [g1 g2] (v, phi_dot)."""
    return np.array([
        [math.cos(theta), 0.0],
        [math.sin(theta), 0.0],
        [math.tan(phi) / wheelbase, 0.0],
        [0.0, 1.0],
    ])


def car_constraint_matrix(theta: float, phi: float, *, wheelbase: float) -> np.ndarray:
    """(2, 4) Pfaffian constraints A(q) q_dot = 0 of the kinematic car; A [g1 g2] = 0.

    Row 1: the rear wheel does not slide sideways, -sin(theta) x' + cos(theta) y' = 0.
    Row 2: the front wheel (at P + L (cos theta, sin theta), heading theta + phi) does not either:
    -sin(theta + phi) x' + cos(theta + phi) y' + L cos(phi) theta' = 0.
    """
    return np.array([
        [-math.sin(theta), math.cos(theta), 0.0, 0.0],
        [-math.sin(theta + phi), math.cos(theta + phi), wheelbase * math.cos(phi), 0.0],
    ])


def integrate_car(pose: Pose, v: float, phi: float, dt: float, *, wheelbase: float) -> Pose:
    """Exact pose of the kinematic car after dt [s] at constant v [m/s] and steering angle phi [rad].

    With phi held, the car turns at omega = v tan(phi) / L: an arc of radius L / tan(phi) about the
    instantaneous centre on the rear axle, which :func:`integrate_unicycle` integrates exactly.
    """
    return integrate_unicycle(pose, v, v * math.tan(phi) / wheelbase, dt)


def ackermann_angles(phi: float, *, wheelbase: float, half_track: float) -> tuple[float, float]:
    """Exact Ackermann angles (left, right) [rad] of the front wheels for the bicycle angle phi [rad].

    Both wheels point at the turning centre (0, L / tan(phi)) on the rear axle:
    tan(delta_left) = tan(phi) / (1 - c tan(phi)), tan(delta_right) = tan(phi) / (1 + c tan(phi)),
    c = half_track / wheelbase; so cot(delta_right) - cot(delta_left) = 2 c = track / wheelbase.
    """
    t = math.tan(phi)
    c = half_track / wheelbase
    return math.atan2(t, 1.0 - c * t), math.atan2(t, 1.0 + c * t)


def steering_for_twist(
    v: float, omega: float, *, wheelbase: float, previous: float, min_speed: float = 1e-3
) -> float:
    """The bicycle steering angle phi = atan(L omega / v) [rad] that realises (v, omega).

    omega / v is the curvature; for a car moving backwards the same curvature needs the same phi
    (atan of L omega / v changes sign with v, as it must: omega = v tan(phi) / L). Below
    ``min_speed`` [m/s] the curvature is undefined (the car cannot turn without moving): the
    previous angle is held, so nothing divides by zero and the wheels do not flap at a stop.
    """
    if abs(v) < min_speed:
        return previous
    return math.atan(wheelbase * omega / v)


# ----- skid steering: the ICR kinematics (Martinez et al. 2005; Mandow et al. 2007) -----------------
def skid_wheels_to_twist(w_left: float, w_right: float, *, r: float, b: float, chi: float = 1.0) -> Twist:
    """Skid-steer forward kinematics with the ICR model: the differential drive with an effective
    half track b_eff = chi b (chi >= 1): v = r(wR + wL)/2, omega = r(wR - wL)/(2 chi b).

    w_left, w_right [rad/s] the side's wheel rates; r [m] wheel radius; b [m] geometric half track;
    chi [-] the track expansion factor. The ICRs of the two sides' wheels lie at +-chi b from the
    centre line (Martinez et al. 2005, "Approximating kinematics for tracked mobile robots"; Mandow
    et al. 2007, "Experimental kinematics for wheeled skid-steer mobile robots"). chi = 1 is the
    differential drive (no sliding).
    """
    return wheels_to_twist(w_left, w_right, r=r, b=chi * b)


def twist_to_skid_wheels(v: float, omega: float, *, r: float, b: float, chi: float = 1.0) -> tuple[float, float]:
    """Inverse of :func:`skid_wheels_to_twist`: the side's wheel rates (left, right) [rad/s]."""
    return twist_to_wheels(v, omega, r=r, b=chi * b)


def integrate_skid(pose: Pose, v: float, omega: float, dt: float, *, x_icr: float = 0.0) -> Pose:
    """Exact pose of P after dt [s] at constant (v, omega) under the ICR model with offset x_icr.

    The ICR lies x_icr [m] ahead of P on the body's x axis (Mandow et al. 2007), so P also moves
    sideways at v_y = -x_icr omega; the point Q = P + x_icr (cos theta, sin theta) has no lateral
    velocity and moves as a unicycle at (v, omega). x_icr = 0 is :func:`integrate_unicycle`.
    """
    if x_icr == 0.0:
        return integrate_unicycle(pose, v, omega, dt)
    x, y, theta = pose
    q = integrate_unicycle(Pose(x + x_icr * math.cos(theta), y + x_icr * math.sin(theta), theta), v, omega, dt)
    return Pose(q.x - x_icr * math.cos(q.theta), q.y - x_icr * math.sin(q.theta), q.theta)
