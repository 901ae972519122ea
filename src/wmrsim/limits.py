"""Command limits: speed and acceleration bounds applied to a kinematic controller's twist.

Saturation scales the whole twist by one factor, so the curvature omega/v (and therefore the
direction the controller asked for) never changes. A robot that cannot turn in place (the car) also
bounds the curvature |omega| <= max_curvature |v|: beyond it omega is clipped, and the shaper reports
it. Actuator-input limits live in the robot's actuators (and ``limits.wheel_torque``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from wmrsim.kinematics import Twist


@dataclass(frozen=True)
class CommandLimits:
    """Bounds on the commanded twist.

    v_max [m/s], omega_max [rad/s]: speed bounds. a_max [m/s^2], alpha_max [rad/s^2]: bounds on how
    fast the command may change (the robot cannot follow a step). max_curvature [1/m]: the largest
    |omega / v| the robot can drive (inf when it can turn in place; set from the robot).
    """

    v_max: float = 1.2
    omega_max: float = 3.0
    a_max: float = 0.8
    alpha_max: float = 3.0
    max_curvature: float = math.inf

    def saturate(self, twist: Twist) -> Twist:
        """Scale (v, omega) down by one factor so that |v| <= v_max and |omega| <= omega_max, then
        clip omega to the curvature bound |omega| <= max_curvature |v|."""
        scale = max(abs(twist.v) / self.v_max, abs(twist.omega) / self.omega_max, 1.0)
        out = Twist(twist.v / scale, twist.omega / scale)
        if math.isinf(self.max_curvature):
            return out
        bound = self.max_curvature * abs(out.v)
        return Twist(out.v, min(max(out.omega, -bound), bound))

    def curvature_exceeded(self, twist: Twist) -> bool:
        """True when ``twist`` asks for more curvature than max_curvature (saturate clips it)."""
        return not math.isinf(self.max_curvature) and abs(twist.omega) > self.max_curvature * abs(twist.v) * (1 + 1e-12)

    def rate_limit(self, twist: Twist, previous: Twist, dt: float) -> Twist:
        """Move from ``previous`` toward ``twist`` by at most (a_max, alpha_max) * dt [s].

        The change is scaled by one factor, so the command moves along a straight line in the
        (v, omega) plane toward the target.
        """
        dv, dw = twist.v - previous.v, twist.omega - previous.omega
        scale = max(abs(dv) / (self.a_max * dt), abs(dw) / (self.alpha_max * dt), 1.0)
        return Twist(previous.v + dv / scale, previous.omega + dw / scale)


class CommandShaper:
    """The command the inner loop follows, one physics step at a time.

    Each controller update sets a new (saturated) target; every physics step the command moves
    toward it along a first-order hold (reaching it one control period after the update, so v_c is
    continuous and its derivative, the inner loop's feedforward, has no spike at each update),
    rate-limited by :meth:`CommandLimits.rate_limit`.
    """

    def __init__(self, limits: CommandLimits, *, steps_per_update: int, dt: float) -> None:
        self.limits, self.steps_per_update, self.dt = limits, steps_per_update, dt
        self.command = self._from = self._target = Twist(0.0, 0.0)
        self._step = 0
        #: True while the last target broke the curvature bound (clipped): counts as saturation
        self.curvature_saturated = False

    def set_target(self, twist: Twist) -> None:
        """A new controller output: saturated, then approached over the next control period."""
        self.curvature_saturated = self.limits.curvature_exceeded(twist)
        self._target = self.limits.saturate(twist)
        self._from, self._step = self.command, 0

    def step(self) -> Twist:
        """Advance one physics step; returns dv_c/dt [m/s^2, rad/s^2] over it (``command`` is v_c)."""
        self._step += 1
        fraction = self._step / self.steps_per_update
        start, target = self._from, self._target
        desired = target if fraction >= 1.0 else Twist(
            start.v + fraction * (target.v - start.v), start.omega + fraction * (target.omega - start.omega)
        )
        previous, self.command = self.command, self.limits.rate_limit(desired, self.command, self.dt)
        return Twist((self.command.v - previous.v) / self.dt, (self.command.omega - previous.omega) / self.dt)
