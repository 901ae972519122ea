"""Path following with a curvature feed-forward.

The law is the kinematic path-following controller in the path's Frenet frame of Samson (1995,
"Control of chained systems: application to path following and time-varying point-stabilization
of mobile robots") and Canudas de Wit, Khennouf, Samson and Sordalen (1993, "Nonlinear control
design for mobile robots"); Fierro and Lewis (1997) use it with a computed-torque inner loop.

Needs a path-following task: ``Observation.reference`` is a
:class:`wmrsim.references.PathSample` (b, e_theta, mu at the closest point D).

Sign convention: b > 0 when P lies to the LEFT of the path (seen along its direction),
e_theta = wrap(theta - path heading), mu > 0 where the path turns left. Then (the Frenet-frame error model)
    b' = v sin(e_theta),   e_theta' = omega - v cos(e_theta) mu / (1 - mu b).
"""

from __future__ import annotations

import math

from pydantic import Field

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerParams, Observation
from wmrsim.kinematics import Twist, sinc
from wmrsim.references import PathSample


class PathFollowingParams(ControllerParams):
    v_L: float = Field(0.4, description="forward speed v_L [m/s] held along the path")
    k1: float = Field(5.0, description="distance gain k1 [1/(m s)]")
    k2: float = Field(2.8, description="heading gain k2 [1/s]")
    min_denominator: float = Field(
        0.1, gt=0, le=1,
        description="1 - mu b is clamped to at least this value [-] (near or past the centre of curvature)",
    )

    def violated_conditions(self) -> list[str]:
        """k1, k2 > 0 (Samson 1995); the Lyapunov argument also needs v_L > 0."""
        return self.not_positive("v_L", "k1", "k2")

    def lyapunov(self, b: float, heading_error: float) -> float:
        """V = b^2 / 2 + v_L e_theta^2 / (2 k1); dV/dt = -(v_L k2 / k1) e_theta^2 <= 0 in closed loop."""
        return 0.5 * b * b + 0.5 * self.v_L * heading_error**2 / self.k1


@CONTROLLERS.register("path_following")
class PathFollowing(Controller):
    """Samson's path following (Samson 1995): drive at v_L and steer with

        omega_c = v_L cos(e_theta) mu / (1 - mu b) - k1 b sin(e_theta)/e_theta - k2 e_theta

    The first term cancels the path's own turning, the rest is the new input xi, so
    e_theta' = xi. For constant v_L > 0, V = b^2/2 + v_L e_theta^2/(2 k1) gives
    V' = -(v_L k2 / k1) e_theta^2 <= 0 (with xi written without a v_L factor, v_L
    enters V). Linearized: b'' + k2 b' + k1 v_L b = 0 (the defaults: s^2 + 2.8 s + 2, poles -1.4 +- 0.2i).

    Singularity: 1 - mu b is the distance to the centre of curvature over the radius; it reaches
    0 at the centre and the projection is undefined beyond. This controller CLAMPS it to at least
    ``min_denominator`` (it does not refuse), so omega_c stays bounded.
    """

    Params = PathFollowingParams
    description = "path following with curvature feed-forward mu/(1 - mu b)"
    reference = ("Samson 1995 path following (Frenet frame, curvature feed-forward); Canudas de Wit, "
                 "Khennouf, Samson & Sordalen 1993")
    task_types = ("path_following",)

    def command(self, obs: Observation, t: float) -> Twist:
        p = self.params
        ref = obs.reference
        if not isinstance(ref, PathSample):
            raise TypeError("path_following needs a path_following task (Observation.reference must be a PathSample)")
        b, e, mu = ref.b, ref.heading_error, ref.curvature
        denominator = max(1.0 - mu * b, p.min_denominator)
        feedforward = p.v_L * math.cos(e) * mu / denominator
        return Twist(p.v_L, feedforward - p.k1 * b * sinc(e) - p.k2 * e)
