"""Command limits: speed and acceleration bounds applied to a kinematic controller's twist.

Saturation scales the whole twist by one factor, so the curvature omega/v (and therefore the
direction the controller asked for) never changes. Wheel-torque limits live in the robot's actuators.
"""

from __future__ import annotations

from dataclasses import dataclass

from wmrsim.kinematics import Twist


@dataclass(frozen=True)
class CommandLimits:
    """Bounds on the commanded twist.

    v_max [m/s], omega_max [rad/s]: speed bounds. a_max [m/s^2], alpha_max [rad/s^2]: bounds on how
    fast the command may change (the robot cannot follow a step).
    """

    v_max: float = 1.2
    omega_max: float = 3.0
    a_max: float = 0.8
    alpha_max: float = 3.0

    def saturate(self, twist: Twist) -> Twist:
        """Scale (v, omega) down by one factor so that |v| <= v_max and |omega| <= omega_max."""
        scale = max(abs(twist.v) / self.v_max, abs(twist.omega) / self.omega_max, 1.0)
        return Twist(twist.v / scale, twist.omega / scale)

    def rate_limit(self, twist: Twist, previous: Twist, dt: float) -> Twist:
        """Move from ``previous`` toward ``twist`` by at most (a_max, alpha_max) * dt [s].

        The change is scaled by one factor, so the command moves along a straight line in the
        (v, omega) plane toward the target.
        """
        dv, dw = twist.v - previous.v, twist.omega - previous.omega
        scale = max(abs(dv) / (self.a_max * dt), abs(dw) / (self.alpha_max * dt), 1.0)
        return Twist(previous.v + dv / scale, previous.omega + dw / scale)
