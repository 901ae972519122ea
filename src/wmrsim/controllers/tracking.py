"""Trajectory tracking: Kanayama et al. 1990, the nonlinear law of Canudas de Wit / Samson, and
input-output feedback linearization of a point ahead of the axle.

All three need a tracking task: ``Observation.reference`` is a
:class:`wmrsim.references.ReferenceSample` (q_r, v_r, omega_r and their derivatives).

Sign convention (all three): the pose error is the reference minus the robot, in the robot frame
(Kanayama et al. 1990, "A stable tracking control method for an autonomous mobile robot", the
error posture): e1 = cos(theta)(x_r - x) + sin(theta)(y_r - y) (reference ahead: e1 > 0),
e2 = -sin(theta)(x_r - x) + cos(theta)(y_r - y) (reference to the left: e2 > 0),
e3 = wrap(theta_r - theta) (reference turned counter-clockwise: e3 > 0). All gains are positive.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field, field_validator

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerContext, ControllerParams, Observation
from wmrsim.kinematics import Twist, pose_error_in_robot_frame, sinc
from wmrsim.references import ReferenceSample


def reference_sample(obs: Observation, controller: str) -> ReferenceSample:
    """The tracking task's sample in ``obs``, or TypeError naming ``controller``."""
    ref = obs.reference
    if not isinstance(ref, ReferenceSample):
        raise TypeError(f"{controller} needs a tracking task (Observation.reference must be a ReferenceSample)")
    return ref


class _PoseErrorTracking(Controller):
    """Base of the laws v_c = v_r cos(e3) + f_v e1, omega_c = omega_r + (steering feedback).

    Kanayama's law and the Canudas de Wit / Samson law share the feed-forward and differ only in
    the feedback; subclasses give :meth:`feedback`.
    """

    task_types = ("tracking",)
    name = "tracking controller"

    def feedback(self, ref: ReferenceSample, e1: float, e2: float, e3: float) -> tuple[float, float]:
        """(along-track term [m/s] added to v_r cos e3, steering term [rad/s] added to omega_r)."""
        raise NotImplementedError

    def command(self, obs: Observation, t: float) -> Twist:
        ref = reference_sample(obs, self.name)
        e1, e2, e3 = pose_error_in_robot_frame(obs.pose, ref.pose)
        dv, domega = self.feedback(ref, e1, e2, e3)
        return Twist(ref.v * math.cos(e3) + dv, ref.omega + domega)


class KanayamaParams(ControllerParams):
    k1: float = Field(1.5, description="along-track gain k1 [1/s] (K_x of Kanayama et al.)")
    k2: float = Field(10.0, description="cross-track gain k2 [1/m^2] (K_y; omega gets k2 v_r e2)")
    k3: float = Field(6.0, description="heading gain k3 [1/m] (K_theta; omega gets k3 v_r sin e3)")

    def violated_conditions(self) -> list[str]:
        """k1, k2, k3 > 0 (Kanayama et al. 1990; the stability proof also needs v_r > 0)."""
        return self.not_positive("k1", "k2", "k3")

    def lyapunov(self, e1: float, e2: float, e3: float) -> float:
        """Kanayama's Lyapunov function, scaled by 2 k1: V = k1 (e1^2 + e2^2) + (2 k1 / k2)(1 - cos e3).

        Along the kinematic closed loop dV/dt = -2 k1 (k1 e1^2 + (k3 / k2) v_r sin^2 e3) <= 0
        (under perfect velocity tracking; Fierro & Lewis 1997 add the velocity-error terms).
        """
        return self.k1 * (e1 * e1 + e2 * e2) + 2.0 * self.k1 / self.k2 * (1.0 - math.cos(e3))


@CONTROLLERS.register("kanayama")
class Kanayama(_PoseErrorTracking):
    """Kanayama's tracking law (Kanayama et al. 1990, the control rule on the error posture):

        v_c     = v_r cos(e3) + k1 e1
        omega_c = omega_r + k2 v_r e2 + k3 v_r sin(e3)

    The inner loop turns v_c into torques (computed torque with u = dv_c/dt + K_c (v_c - v),
    Fierro & Lewis 1997). The Lyapunov function (:meth:`KanayamaParams.lyapunov`) proves uniform
    asymptotic stability for k1, k2, k3 > 0 and v_r > 0; with v_r = 0 only e1 is controlled.
    Linearized on a straight reference, (e2, e3) obey s^2 + k3 v_r s + k2 v_r^2 = 0 (critically
    damped for k3^2 = 4 k2): the defaults give poles near -0.95 rad/s at v_r = 0.3 m/s.
    """

    Params = KanayamaParams
    description = "Kanayama trajectory tracking (backstepping-ready velocity law)"
    reference = ("Kanayama, Kimura, Miyazaki & Noguchi 1990, 'A stable tracking control method for an "
                 "autonomous mobile robot' (ICRA): control rule and Lyapunov function")
    name = "kanayama"

    def feedback(self, ref: ReferenceSample, e1: float, e2: float, e3: float) -> tuple[float, float]:
        p = self.params
        return p.k1 * e1, p.k2 * ref.v * e2 + p.k3 * ref.v * math.sin(e3)


class LyapunovTrackingParams(ControllerParams):
    k: float = Field(10.0, description="weight k [1/m^2] of the position error in V = k/2 (e1^2 + e2^2) + e3^2/2")
    zeta: float = Field(0.7, description="damping zeta [-] of the gains f1 = f2 = 2 zeta sqrt(omega_r^2 + k v_r^2)")
    f_min: float = Field(0.2, description="floor [1/s] of f1 and f2, so they stay > 0 when v_r = omega_r = 0")

    def violated_conditions(self) -> list[str]:
        """k > 0 and f1, f2 > 0 everywhere (zeta > 0 and f_min > 0 ensure it; Canudas de Wit et al. 1993)."""
        return self.not_positive("k", "zeta", "f_min")

    def gains(self, v_r: float, omega_r: float) -> tuple[float, float]:
        """(f1, f2) [1/s] = max(2 zeta sqrt(omega_r^2 + k v_r^2), f_min)."""
        f = max(2.0 * self.zeta * math.sqrt(omega_r * omega_r + self.k * v_r * v_r), self.f_min)
        return f, f

    def lyapunov(self, e1: float, e2: float, e3: float) -> float:
        """V = k/2 (e1^2 + e2^2) + e3^2 / 2; dV/dt = -k f1 e1^2 - f2 e3^2 <= 0."""
        return 0.5 * self.k * (e1 * e1 + e2 * e2) + 0.5 * e3 * e3


@CONTROLLERS.register("lyapunov_tracking")
class LyapunovTracking(_PoseErrorTracking):
    """The nonlinear tracking law of Canudas de Wit, Khennouf, Samson and Sordalen (1993,
    "Nonlinear control design for mobile robots"; Siciliano et al., ch. 11, "Trajectory tracking",
    nonlinear control).

    With Kanayama's error posture and the inputs u1 = -v + v_r cos e3, u2 = omega_r - omega:

        u1 = -f1 e1,   u2 = -k v_r (sin e3 / e3) e2 - f2 e3
        =>  v_c = v_r cos(e3) + f1 e1,   omega_c = omega_r + k v_r sinc(e3) e2 + f2 e3

    sinc(e3) = sin(e3)/e3 -> 1 at e3 = 0 (:func:`wmrsim.kinematics.sinc`). With
    f1 = f2 = 2 zeta sqrt(omega_r^2 + k v_r^2), the linearization about a constant reference has
    the characteristic polynomial (s + 2 zeta a)(s^2 + 2 zeta a s + a^2), a = sqrt(omega_r^2 + k v_r^2).
    """

    Params = LyapunovTrackingParams
    description = "Lyapunov-based trajectory tracking, u2 = -k v_r sinc(e3) e2 - f2 e3"
    reference = ("Canudas de Wit, Khennouf, Samson & Sordalen 1993, 'Nonlinear control design for mobile "
                 "robots'; Siciliano et al., Robotics: Modelling, Planning and Control, ch. 11 (nonlinear tracking)")
    name = "lyapunov_tracking"

    def feedback(self, ref: ReferenceSample, e1: float, e2: float, e3: float) -> tuple[float, float]:
        p = self.params
        f1, f2 = p.gains(ref.v, ref.omega)
        return f1 * e1, p.k * ref.v * sinc(e3) * e2 + f2 * e3


class IOLinearizationParams(ControllerParams):
    x_m: float = Field(0.15, description="offset [m] of the controlled point ahead of the axle midpoint P")
    y_m: float = Field(0.0, description="offset [m] of the controlled point to the left of P")
    k_p: float = Field(1.0, description="position gain K_p [1/s^2]")
    k_v: float = Field(2.0, description="velocity gain K_v [1/s]")

    @field_validator("x_m")
    @classmethod
    def _off_axle(cls, value: float) -> float:
        if abs(value) < 1e-6:
            raise ValueError(
                f"x_m={value} puts the controlled point on the wheel axis, where the decoupling matrix "
                "Phi (det Phi = x_m) is singular; choose x_m != 0 (e.g. 0.15 m ahead)"
            )
        return value

    def violated_conditions(self) -> list[str]:
        """k_p, k_v > 0 (Hurwitz error dynamics); x_m > 0 (stable heading zero dynamics driving forward)."""
        broken = self.not_positive("k_p", "k_v")
        if not self.x_m > 0:
            broken.append(f"x_m > 0 (got x_m={self.x_m}: a point behind the axle has unstable zero dynamics "
                          "when the reference moves forward)")
        return broken


@CONTROLLERS.register("io_linearization")
class IOLinearization(Controller):
    """Input-output feedback linearization of a point ahead of the axle.

    Siciliano et al., "Robotics: Modelling, Planning and Control", ch. 11 ("Trajectory tracking",
    input/output linearization of a point B ahead of the wheel axle); De Luca, Oriolo & Vendittelli
    2001, "Control of wheeled mobile robots: an experimental overview"; Fierro & Lewis 1997 use the
    same output with a dynamic inner loop.

    Output: y = (x, y) + R(theta) (x_m, y_m). About P (the unicycle's S(q)) the
    decoupling matrix is Phi = [[cos, -y_m cos - x_m sin], [sin, -y_m sin + x_m cos]],
    det Phi = x_m: the point must not lie on the wheel axis.
    With y' = Phi v, the state feedback u = Phi^-1 (w - Phi' v) gives y'' = w,
    and w = y_d'' + K_v (y_d' - y') + K_p (y_d - y) makes e = y - y_d obey
    e'' + K_v e' + K_p e = 0: poles at s = (-K_v +- sqrt(K_v^2 - 4 K_p)) / 2 (K_p, K_v > 0).

    The desired output is the same offset point on the reference unicycle:
    y_d = p_r + R(theta_r) m, with y_d', y_d'' from v_r, omega_r, v_r', omega_r'.
    u is an acceleration (v' = u); the controller integrates it once per control step
    (the dynamic extension) and commands v_c; the inner loop makes v follow v_c. The
    integrator is kept within the command limits, so it does not wind up. v in the feedback
    (y' = Phi v, Phi' v) is the measured velocity estimate.
    """

    Params = IOLinearizationParams
    description = "input-output feedback linearization of a point ahead of the axle, PD on its error"
    reference = ("input/output linearization of a point ahead of the axle: Siciliano et al., Robotics: "
                 "Modelling, Planning and Control, ch. 11; De Luca, Oriolo & Vendittelli 2001")
    task_types = ("tracking",)

    def reset(self, context: ControllerContext) -> None:
        super().reset(context)
        self._command: Twist | None = None
        self._t_prev = 0.0

    def point(self, x: float, y: float, theta: float) -> np.ndarray:
        """The controlled point y = (x, y) + R(theta) m."""
        p = self.params
        c, s = math.cos(theta), math.sin(theta)
        return np.array([x + c * p.x_m - s * p.y_m, y + s * p.x_m + c * p.y_m])

    def desired(self, ref: ReferenceSample) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(y_d, y_d', y_d'') of the offset point carried by the reference unicycle."""
        p = self.params
        c, s = math.cos(ref.theta), math.sin(ref.theta)
        m = np.array([c * p.x_m - s * p.y_m, s * p.x_m + c * p.y_m])  # R(theta_r) m
        m_perp = np.array([-m[1], m[0]])  # d/dtheta R(theta_r) m
        y_d = np.array([ref.x, ref.y]) + m
        dy_d = ref.velocity() + ref.omega * m_perp
        ddy_d = ref.acceleration() + ref.domega * m_perp - ref.omega**2 * m
        return y_d, dy_d, ddy_d

    def command(self, obs: Observation, t: float) -> Twist:
        p = self.params
        ref = reference_sample(obs, "io_linearization")
        if self._command is None:
            self._command, self._t_prev = obs.twist, t
        dt = t - self._t_prev
        self._t_prev = t
        x, y, theta = obs.pose
        v, omega = obs.twist
        c, s = math.cos(theta), math.sin(theta)
        phi = np.array([[c, -p.y_m * c - p.x_m * s], [s, -p.y_m * s + p.x_m * c]])
        # Phi' v = omega dPhi/dtheta v
        phi_dot_v = omega * np.array([-s * v + (p.y_m * s - p.x_m * c) * omega,
                                      c * v + (-p.y_m * c - p.x_m * s) * omega])
        dy = phi @ np.array([v, omega])
        y_d, dy_d, ddy_d = self.desired(ref)
        w = ddy_d + p.k_v * (dy_d - dy) + p.k_p * (y_d - self.point(x, y, theta))
        u = np.linalg.solve(phi, w - phi_dot_v)
        limits = self.context.limits
        target = limits.saturate(Twist(self._command.v + u[0] * dt, self._command.omega + u[1] * dt))
        self._command = limits.rate_limit(target, self._command, dt) if dt > 0 else target
        return self._command
