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


def first_order_hold(v0: float, w0: float, v1: float, w1: float, fraction: float) -> tuple[float, float]:
    """The point ``fraction`` [-] of the way from (v0, w0) to the target (v1, w1) [m/s, rad/s]; the target
    itself from fraction 1 on. Plain floats: the Python path and the compiled kernel run this function."""
    if fraction < 1.0:
        return v0 + fraction * (v1 - v0), w0 + fraction * (w1 - w0)
    return v1, w1


def rate_limited(v1: float, w1: float, pv: float, pw: float, dv_max: float, dw_max: float) -> tuple[float, float]:
    """(pv, pw) moved toward (v1, w1) by at most (dv_max, dw_max) in one step, both by one factor (so the
    command moves along a straight line in the (v, omega) plane): ``CommandLimits.rate_limit`` in floats."""
    dv, dw = v1 - pv, w1 - pw
    scale = max(abs(dv) / dv_max, abs(dw) / dw_max, 1.0)
    return pv + dv / scale, pw + dw / scale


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
    a_brake_max: float | None = None
    a_reverse_max: float | None = None
    jerk_max: float | None = None

    @property
    def profile_limited(self) -> bool:
        """Whether any of the speed-profile limits (braking, reversing, jerk) is set."""
        return self.a_brake_max is not None or self.a_reverse_max is not None or self.jerk_max is not None

    def profile_limit(self, twist: Twist, previous: Twist, accel: float, dt: float) -> tuple[Twist, bool]:
        """Move from ``previous`` toward ``twist`` within the speed-profile limits; (twist, limited).

        dv/dt is bounded by a_max speeding up forwards, a_reverse_max (default a_max) speeding up
        backwards, a_brake_max (default a_max) while |v| falls, and changes by at most jerk_max dt
        from ``accel`` [m/s^2], the previous step's dv/dt (and |dv/dt| <= sqrt(2 jerk_max |dv|), so it
        arrives without overshoot). omega moves by at most alpha_max dt;
        when v is held back, omega = v kappa with kappa = twist.omega / twist.v, the curvature
        of the command (so the robot stays on the commanded arc), both scaled down together if
        that breaks omega_max.
        """
        v0, wanted = previous.v, (twist.v - previous.v) / dt
        lo, hi = -math.inf, math.inf
        if self.jerk_max is not None:
            lo, hi = accel - self.jerk_max * dt, accel + self.jerk_max * dt
        a = min(max(wanted, lo), hi)
        if self.jerk_max is not None:  # ease off in time to arrive with dv/dt = 0, without overshoot
            dv, step = abs(twist.v - v0), self.jerk_max * dt * dt
            if dv <= step and abs(accel) <= self.jerk_max * dt:
                a = wanted  # within one jerk step of the target: land on it
            else:  # the largest k j dt from which steps of j dt down to 0 cover dv: j dt^2 k (k + 1) / 2 = dv
                cap = self.jerk_max * dt * 0.5 * (math.sqrt(1.0 + 8.0 * dv / step) - 1.0)
                a = min(max(a, -cap), cap)
        forward_up, backward_up = self.a_max, self.a_reverse_max or self.a_max
        brake = self.a_brake_max or self.a_max
        if a > 0.0:
            bound = brake if v0 < 0.0 else forward_up
            a = min(a, bound)
        elif a < 0.0:
            bound = brake if v0 > 0.0 else backward_up
            a = max(a, -bound)
        v = v0 + a * dt
        limited = a != wanted
        dw = twist.omega - previous.omega
        omega = previous.omega + min(max(dw, -self.alpha_max * dt), self.alpha_max * dt)
        if limited and abs(twist.v) > 1e-9:
            omega = twist.omega * v / twist.v
            scale = max(abs(omega) / self.omega_max, 1.0)
            v, omega = v / scale, omega / scale
        return Twist(v, omega), limited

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
    rate-limited by :meth:`CommandLimits.rate_limit`, or, when braking, reversing or jerk limits
    are set, by :meth:`CommandLimits.profile_limit` (which keeps the curvature).
    """

    def __init__(self, limits: CommandLimits, *, steps_per_update: int, dt: float) -> None:
        self.limits, self.steps_per_update, self.dt = limits, steps_per_update, dt
        #: the command v_c [m/s], omega_c [rad/s] (floats: the runner's hot path reads these)
        self.v = self.omega = 0.0
        self._from = self._target = (0.0, 0.0)
        self._step = 0
        #: True while the last target broke the curvature bound (clipped): counts as saturation
        self.curvature_saturated = False
        #: True when the speed-profile limits held the last step's v back (profile limits only)
        self.profile_saturated = False
        self._accel = 0.0
        self._profile = limits.profile_limited
        self._dv_max, self._dw_max = limits.a_max * dt, limits.alpha_max * dt

    @property
    def command(self) -> Twist:
        """The current command v_c."""
        return Twist(self.v, self.omega)

    def set_target(self, twist: Twist) -> None:
        """A new controller output: saturated, then approached over the next control period."""
        self.curvature_saturated = self.limits.curvature_exceeded(twist)
        self._target = tuple(self.limits.saturate(twist))
        self._from, self._step = (self.v, self.omega), 0

    def step(self) -> Twist:
        """Advance one physics step; returns dv_c/dt [m/s^2, rad/s^2] over it (``command`` is v_c)."""
        return Twist(*self.advance())

    def advance(self) -> tuple[float, float]:
        """:meth:`step` in plain floats: (dv_c/dt, domega_c/dt) over the step; ``v``, ``omega`` are v_c."""
        self._step += 1
        (v0, w0), (v1, w1) = self._from, self._target
        v1, w1 = first_order_hold(v0, w0, v1, w1, self._step / self.steps_per_update)
        pv, pw = self.v, self.omega
        dt = self.dt
        if self._profile:
            command, self.profile_saturated = self.limits.profile_limit(Twist(v1, w1), Twist(pv, pw), self._accel, dt)
            self.v, self.omega = command
            self._accel = (self.v - pv) / dt
        else:  # CommandLimits.rate_limit
            self.v, self.omega = rate_limited(v1, w1, pv, pw, self._dv_max, self._dw_max)
        return (self.v - pv) / dt, (self.omega - pw) / dt
