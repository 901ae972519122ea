"""Path-tracking laws a car user expects: pure pursuit, Stanley and rear-wheel feedback.

All three follow the path of a ``path_following`` task (``ControllerContext.path``, the geometry,
and ``Observation.reference``, a :class:`wmrsim.references.PathSample` at P's closest point) at a
constant speed v_L, and return the universal command (v, omega); the car's adapter turns omega into
the steering angle phi = atan(L omega / v), so a law that computes a steering angle delta returns
omega = v tan(delta) / L. Sign conventions as in ``controllers/path_following.py``: b > 0 left of the
path, e_theta = wrap(theta - path heading), curvature mu > 0 turning left.

Defaults are tuned for the 0.33 m wheelbase of the bundled F1TENTH-scale car at 1-2 m/s.
"""

from __future__ import annotations

import math

from pydantic import Field

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerContext, ControllerParams, Observation
from wmrsim.kinematics import Twist, sinc, wrap_angle
from wmrsim.references import Path, PathSample


def _sample(obs: Observation, controller: str) -> PathSample:
    ref = obs.reference
    if not isinstance(ref, PathSample):
        raise TypeError(f"{controller} needs a path_following task (Observation.reference must be a PathSample)")
    return ref


def _path(context: ControllerContext, controller: str) -> Path:
    if context.path is None:
        raise TypeError(f"{controller} needs a path_following task (ControllerContext.path is None)")
    return context.path


class PurePursuitParams(ControllerParams):
    v_L: float = Field(1.5, description="forward speed [m/s] along the path")
    k: float = Field(0.1, description="look-ahead time k [s]: L_d = k |v| + L_min")
    L_min: float = Field(0.3, description="minimum look-ahead distance L_min [m] (about one wheelbase)")

    def violated_conditions(self) -> list[str]:
        """v_L, L_min > 0: a positive look-ahead ahead of a car driving forward (Coulter 1992)."""
        return self.not_positive("v_L", "L_min")


@CONTROLLERS.register("pure_pursuit")
class PurePursuit(Controller):
    """Pure pursuit (Coulter 1992, CMU-RI-TR-92-01; Amidi 1990): steer onto the circle through P,
    tangent to the heading, that passes through the goal point G on the path a look-ahead distance
    L_d = k |v| + L_min ahead of P's closest point:

        alpha = atan2(G - P) - theta,   kappa = 2 sin(alpha) / |G - P|,   omega = v_L kappa

    (for the car, phi = atan(2 L sin(alpha) / |G - P|)). On an arc or a line the circle through G is
    the path itself, so the steady error vanishes; where the curvature changes (a corner's ends) it
    cuts the corner, by more the longer L_d. A shorter L_d tracks closer but steers harder (with the
    defaults, L_d = 0.45 m at 1.5 m/s, the steering rate limit acts on 8% of the lap).
    """

    Params = PurePursuitParams
    description = "pure pursuit: arc to a look-ahead point, L_d = k v + L_min"
    reference = "Coulter 1992 (CMU-RI-TR-92-01), 'Implementation of the Pure Pursuit Path Tracking Algorithm'"
    task_types = ("path_following",)

    def command(self, obs: Observation, t: float) -> Twist:
        p = self.params
        sample = _sample(obs, "pure_pursuit")
        look_ahead = p.k * abs(p.v_L) + p.L_min
        goal = _path(self.context, "pure_pursuit").at(sample.s + look_ahead)
        dx, dy = goal.x - obs.pose.x, goal.y - obs.pose.y
        distance = math.hypot(dx, dy)
        alpha = wrap_angle(math.atan2(dy, dx) - obs.pose.theta)
        return Twist(p.v_L, p.v_L * 2.0 * math.sin(alpha) / max(distance, 1e-6))


class StanleyParams(ControllerParams):
    v_L: float = Field(1.5, description="forward speed [m/s] along the path")
    k: float = Field(2.5, description="cross-track gain k [1/s] in atan(k e / (k_soft + v))")
    k_soft: float = Field(0.5, description="softening speed k_soft [m/s]: keeps the gain finite at low speed")
    curvature_feedforward: bool = Field(
        True, description="add the path's steering angle atan(L mu) at the front axle's closest point")

    def violated_conditions(self) -> list[str]:
        """v_L, k, k_soft > 0: the front-axle error then decays (Thrun et al. 2006, sec. 9)."""
        return self.not_positive("v_L", "k", "k_soft")


@CONTROLLERS.register("stanley")
class Stanley(Controller):
    """The Stanley steering law (Thrun et al. 2006, J. Field Robotics 23(9); Hoffmann et al. 2007):

        delta = -e_theta_f + atan(k e_f / (k_soft + |v|))  (+ atan(L mu_f) feed-forward)

    with the cross-track error e_f of the FRONT axle (its distance to the path, > 0 when the path is
    to its left, i.e. e_f = -b_f) and e_theta_f the heading error at the front axle's closest point.
    delta is clipped to +-pi/2 and returned as omega = v tan(delta) / L. Linearized, e_f decays as
    exp(-k t) for k_soft << v. Needs the wheelbase L (a robot with a front axle).
    """

    Params = StanleyParams
    description = "Stanley: heading error plus atan(k e / (k_soft + v)) at the front axle"
    reference = "Thrun et al. 2006, 'Stanley: The robot that won the DARPA Grand Challenge', sec. 9"
    task_types = ("path_following",)
    needs = frozenset({"front_axle"})

    def command(self, obs: Observation, t: float) -> Twist:
        p = self.params
        L = self.context.wheelbase
        x, y, theta = obs.pose
        front = (x + L * math.cos(theta), y + L * math.sin(theta))
        point, b_front = _path(self.context, "stanley").project(*front)
        heading_error = wrap_angle(theta - point.heading)
        delta = -heading_error + math.atan2(p.k * -b_front, p.k_soft + abs(p.v_L))
        if p.curvature_feedforward:
            delta += math.atan(L * point.curvature)
        delta = min(max(delta, -0.5 * math.pi + 1e-3), 0.5 * math.pi - 1e-3)
        return Twist(p.v_L, p.v_L * math.tan(delta) / L)


class RearWheelFeedbackParams(ControllerParams):
    v_L: float = Field(1.5, description="forward speed [m/s] along the path")
    k_e: float = Field(4.0, description="cross-track gain k_e [1/m^2]")
    k_theta: float = Field(3.0, description="heading gain k_theta [1/m]")
    min_denominator: float = Field(0.1, gt=0, le=1, description="1 - mu b is clamped to at least this [-]")

    def violated_conditions(self) -> list[str]:
        """v_L, k_e, k_theta > 0: dV/dt <= 0 for V = b^2 + e_theta^2 / k_e (Samson 1995)."""
        return self.not_positive("v_L", "k_e", "k_theta")


@CONTROLLERS.register("rear_wheel_feedback")
class RearWheelFeedback(Controller):
    """Rear-wheel position feedback (Samson 1995; Paden et al. 2016, IEEE T-IV 1(1), sec. V-B):

        omega = v mu cos(e_theta) / (1 - mu b) - k_theta |v| e_theta - k_e v sinc(e_theta) b

    with sinc(e_theta) = sin(e_theta) / e_theta -> 1 at e_theta = 0 (a well-known implementation
    writes sin(e_theta) / e_theta and divides by zero on the path). With V = b^2 + e_theta^2 / k_e,
    dV/dt = -2 (k_theta / k_e) |v| e_theta^2 <= 0. Linearized about the path at speed v:
    b'' + k_theta |v| b' + k_e v^2 b = 0 (defaults at 1.5 m/s: s^2 + 4.5 s + 9, zeta = 0.75).
    """

    Params = RearWheelFeedbackParams
    description = "rear-wheel feedback: curvature feed-forward, k_theta |v| e_theta, k_e v sinc(e_theta) b"
    reference = ("Samson 1995; Paden et al. 2016, 'A Survey of Motion Planning and Control Techniques for "
                 "Self-driving Urban Vehicles'")
    task_types = ("path_following",)

    def command(self, obs: Observation, t: float) -> Twist:
        p = self.params
        sample = _sample(obs, "rear_wheel_feedback")
        b, e, mu, v = sample.b, sample.heading_error, sample.curvature, p.v_L
        denominator = max(1.0 - mu * b, p.min_denominator)
        omega = v * mu * math.cos(e) / denominator - p.k_theta * abs(v) * e - p.k_e * v * sinc(e) * b
        return Twist(v, omega)
