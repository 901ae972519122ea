"""Point stabilization by time-varying feedback.

Brockett's condition (Brockett 1983, "Asymptotic stability and feedback stabilization") rules out any smooth time-invariant feedback that makes a
pose of the unicycle asymptotically stable. Both laws here escape it through explicit time
dependence: Samson's smooth time-periodic law (Samson 1993, "Time-varying feedback stabilization
of car-like wheeled mobile robots", and Samson 1995; slow, at most t^-1/2) and M'Closkey and
Murray's continuous, homogeneous law on the chained form (M'Closkey & Murray 1997, "Exponential
stabilization of driftless nonlinear control systems using homogeneous feedback"; exponential
in the homogeneous norm).

Both work in the goal frame: the pose q = (x, y, theta) below is the robot's pose expressed in the
goal's coordinates (:func:`~wmrsim.kinematics.pose_in_frame`), so the goal is the origin with
heading 0 "without loss of generality". Time t [s] is the case's time.
"""

from __future__ import annotations

import math

from pydantic import Field

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerContext, ControllerParams, Observation
from wmrsim.kinematics import (
    Pose,
    Twist,
    chained_form,
    chained_inputs_to_twist,
    pose_error_in_robot_frame,
    pose_in_frame,
)


def sinc(x: float) -> float:
    """sin(x)/x, equal to 1 at x = 0 (Taylor series below |x| = 1e-4, exact to double precision)."""
    return 1.0 - x * x / 6.0 if abs(x) < 1e-4 else math.sin(x) / x


class SamsonParams(ControllerParams):
    k1: float = Field(1.0, description="longitudinal error gain [1/s] of the tracking law")
    k2: float = Field(10.0, description="lateral error gain [1/m^2] of the tracking law")
    k3: float = Field(1.0, description="heading error gain [1/s] of the tracking law")
    k5: float = Field(0.5, description="gain pulling the virtual reference back to the goal [1/s]")
    excitation_gain: float = Field(
        5.0, description="gain k_g of g = k_g ||e_p||^p sin(W t) [m^(1-p)/s] (1 in the textbook example)"
    )
    excitation_power: float = Field(
        2.0, ge=1, description="exponent p of g = k_g ||e_p||^p sin(W t) [-] (2 in the textbook example)"
    )
    excitation_frequency: float = Field(
        1.0, gt=0, description="frequency W of the excitation sin(W t) [rad/s] (1 in the textbook example)"
    )

    def violated_conditions(self) -> list[str]:
        """k1, k2, k3, k5 > 0 (Samson); and g must excite (k_g > 0), or Brockett's condition bites."""
        broken = self.not_positive("k1", "k2", "k3", "k5")
        if not self.excitation_gain > 0:
            broken.append(
                f"excitation_gain > 0 (got {self.excitation_gain}; without the time-varying term no "
                "smooth feedback stabilizes a pose, Brockett's condition)"
            )
        return broken


@CONTROLLERS.register("samson_time_varying")
class SamsonTimeVarying(Controller):
    """Samson's smooth time-periodic point stabilizer (Samson 1993, 1995).

    A virtual reference cart moves on the goal's x axis, q_r = (x_r, 0, 0), v_r = (v_r, 0)
    and the robot tracks it with Samson's tracking law, while the cart itself
    is driven home by

        x_r' = v_r = -k5 x_r + g(e_p, t),   g = k_g ||e_p||^p sin(W t)

    with e_p = (e1, e2, e3) = T_e(q_r - q), the error in the robot frame (Kanayama's error posture, e3 in
    rad), so ||e_p||^2 = e1^2 + e2^2 + e3^2 mixes m^2 and rad^2 as the textbook example does
    (generalized here to g = k_g ||e_p||^p sin(W t); the example has k_g = 1, p = 2, W = 1 rad/s). The velocity command is

        v     = v_r cos(e3) + k1 e1
        omega = k2 v_r (sin(e3)/e3) e2 + k3 e3

    Derivation (omega_r = 0 here). With omega_r = 0 the tracking
    error obeys e1' = omega e2 - v + v_r cos e3, e2' = -omega e1 + v_r sin e3, e3' = -omega, so
    the law gives e1' = omega e2 - k1 e1, e3' = -k2 v_r sinc(e3) e2 - k3 e3, and
    V = (e1^2 + e2^2)/2 + e3^2/(2 k2) has V' = -k1 e1^2 - (k3/k2) e3^2 <= 0. Where e_p != 0 the
    excitation g keeps v_r moving, which is what makes e2 observable in V' (the LaSalle argument);
    as e_p -> 0, g -> 0 and x_r -> 0 at rate k5.

    Convergence is slow (smooth time-periodic laws converge at most like t^-1/2, Samson 1995;
    M'Closkey & Murray 1997). Averaging makes it quantitative near the goal, with e2 dominant: e3 is e2 v_r
    filtered by the pole k3, e3 ~ -k2 v_r e2 / (k3 + i W); x_r filters g, so v_r = g iW / (k5 + iW);
    and e2' ~ v_r e3. With g = k_g |e2|^p sin(W t) the average is e2' = -(K / 2p) e2^(2p+1),
        K = p k2 k_g^2 k3 W^2 / ((k3^2 + W^2)(k5^2 + W^2)),
    so e2^(-2p) = e2(0)^(-2p) + K t and e2 ~ t^(-1/(2p)): t^-1/4 for the example's p = 2, the
    t^-1/2 bound only for p = 1 (a g that is not smooth at e_p = 0). ``excitation_power`` sets p;
    tests/test_stabilization.py checks the law and K on the kinematic plant.

    Not in the textbook law: v_r is clipped to the command limit +-v_max. Far from the goal g grows like
    ||e_p||^2; once the robot's command saturates, e_p grows with x_r and x_r' ~ x_r^2 escapes in
    finite time (parking_samson's start (-0.6, 0.3, 0.5) did, with k_g = 2, k2 = 4 and
    v_max = 0.5 m/s). The clip keeps the virtual cart within reach and changes nothing near the goal.

    Signs: e = T_e(q_r - q), as for Kanayama's law; all gains positive. The reference state x_r
    starts at 0 (on the goal) and is advanced between calls by the held v_r, exactly as the
    reference cart would move. dv_c/dt is not needed: the runner's inner loop receives the
    rate of the rate-limited command.
    """

    Params = SamsonParams
    description = "Samson's smooth time-periodic point stabilization (slow: a power of t)"
    reference = ("Samson 1993, 'Time-varying feedback stabilization of car-like wheeled mobile robots' "
                 "(IJRR); Samson 1995 (IEEE TAC)")
    task_types = ("pose",)
    needs = frozenset({"turn_in_place"})

    def reset(self, context: ControllerContext) -> None:
        super().reset(context)
        self.x_r = 0.0
        self._last: tuple[float, float] | None = None  # (t, v_r) of the previous call

    def command(self, obs: Observation, t: float) -> Twist:
        p = self.params
        if self._last is not None:
            t_prev, v_r_prev = self._last
            self.x_r += v_r_prev * (t - t_prev)
        q = pose_in_frame(obs.pose, obs.goal)
        e1, e2, e3 = pose_error_in_robot_frame(q, Pose(self.x_r, 0.0, 0.0))
        size = (e1 * e1 + e2 * e2 + e3 * e3) ** (0.5 * p.excitation_power)
        g = p.excitation_gain * size * math.sin(p.excitation_frequency * t)
        v_max = self.context.limits.v_max
        v_r = min(max(-p.k5 * self.x_r + g, -v_max), v_max)
        self._last = (t, v_r)
        return Twist(v_r * math.cos(e3) + p.k1 * e1, p.k2 * v_r * sinc(e3) * e2 + p.k3 * e3)


class ChainedFormParams(ControllerParams):
    rate: float = Field(
        1.0, gt=0, description="time scale lambda [1/s]: gains and frequency of the law times lambda (1 in M'Closkey & Murray)"
    )
    length_scale: float = Field(
        1.0, gt=0, description="length L [m] that makes eta1, eta3 dimensionless (1 m in the textbook example)"
    )
    rho_min: float = Field(
        1e-9, gt=0, description="homogeneous norm below which the command is exactly zero [-]"
    )


@CONTROLLERS.register("chained_form")
class ChainedForm(Controller):
    """M'Closkey-Murray exponential stabilizer on the chained form (M'Closkey & Murray 1997).

    Coordinates (:func:`~wmrsim.kinematics.chained_form`, Murray & Sastry 1993), in the goal frame and scaled
    by the length L: z1 = eta1 / L, z2 = eta2 = theta, z3 = eta3 / L. Then

        z1' = u1 = (v - eta3 omega) / L,   z2' = u2 = omega,   z3' = z1 u2

    (eta3' = eta1 omega, divided by L). The law, time-scaled by lambda = ``rate``:

        u1 = lambda (-z1 + (z3 / rho) cos(lambda t))
        u2 = lambda (-z2 - (z3^2 / rho^3) sin(lambda t))
        rho = (z1^4 + z2^4 + z3^2)^(1/4)

    and back to the robot: omega = u2, v = L u1 + eta3 omega.

    Why it works. The closed loop is homogeneous of degree 0 for the dilation
    (z1, z2, z3) -> (s z1, s z2, s^2 z3), under which rho has degree 1; such a (continuous,
    time-periodic) system that is asymptotically stable is exponentially stable in rho:
    rho(t) <= C rho(0) exp(-gamma t). The mechanism: z1 low-pass filters (z3/rho) cos t, lagging
    it by 45 degrees, so z1 u2 contains -(z3^3/rho^4)(cos t + sin t) sin t / 2 + ..., whose average
    -(z3^3/rho^4)/4 shrinks z3. Time-scaling by lambda multiplies gamma by lambda exactly (the
    closed loop in tau = lambda t is the one with lambda = 1), and gamma(lambda = 1) = 0.119 1/s on the unit
    chained form, the same from every start tried (a fit of log rho over t in [20, 60] s of an RK4
    integration; tests/test_stabilization.py fits it again on the robot). Position and heading
    errors are of order rho (z1 ~ rho cos t), so they shrink at the same rate, oscillating.
    The law is continuous at rho = 0 since |z3| <= rho^2 gives |z3|/rho <= rho and
    z3^2/rho^3 <= rho; below ``rho_min`` it returns zero.

    The textbook normalization (L = 1 m) mixes metres and radians in rho, as does any L; L sets which counts as "large".
    Sign convention: M'Closkey and Murray's, all terms as in their law; the heading is wrapped, so starts need
    |theta - theta_goal| < pi.
    """

    Params = ChainedFormParams
    description = "M'Closkey-Murray homogeneous time-varying stabilization (exponential)"
    reference = ("M'Closkey & Murray 1997, 'Exponential stabilization of driftless nonlinear control systems "
                 "using homogeneous feedback'; chained form: Murray & Sastry 1993")
    task_types = ("pose",)
    needs = frozenset({"turn_in_place"})

    def reset(self, context: ControllerContext) -> None:
        super().reset(context)

    def command(self, obs: Observation, t: float) -> Twist:
        p = self.params
        eta = chained_form(pose_in_frame(obs.pose, obs.goal))
        z1, z2, z3 = eta[0] / p.length_scale, eta[1], eta[2] / p.length_scale
        rho = (z1**4 + z2**4 + z3**2) ** 0.25
        if rho < p.rho_min:
            return Twist(0.0, 0.0)
        lam = p.rate
        u1 = lam * (-z1 + z3 / rho * math.cos(lam * t))
        u2 = lam * (-z2 - z3 * z3 / rho**3 * math.sin(lam * t))
        return chained_inputs_to_twist(eta, p.length_scale * u1, u2)


def homogeneous_norm(pose: Pose, goal: Pose, *, length_scale: float = 1.0) -> float:
    """The homogeneous norm rho of M'Closkey & Murray's law for ``pose`` relative to ``goal`` (the chained form's distance) [-]."""
    eta1, eta2, eta3 = chained_form(pose_in_frame(pose, goal))
    return ((eta1 / length_scale) ** 4 + eta2**4 + (eta3 / length_scale) ** 2) ** 0.25
