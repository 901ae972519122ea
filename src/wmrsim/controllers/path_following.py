"""Path following with a curvature feed-forward (seed 003 eqs. 42-45).

Needs a path-following task: ``Observation.reference`` is a
:class:`wmrsim.references.PathSample` (b, e_theta, mu at the closest point D).

Sign convention: b > 0 when P lies to the LEFT of the path (seen along its direction),
e_theta = wrap(theta - path heading), mu > 0 where the path turns left. Then (seed 003 eq. 42)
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
        """Seed 003 after eq. 44: k1, k2 > 0; the Lyapunov argument also needs v_L > 0."""
        return self.not_positive("v_L", "k1", "k2")

    def lyapunov(self, b: float, heading_error: float) -> float:
        """V = b^2 / 2 + v_L e_theta^2 / (2 k1); dV/dt = -(v_L k2 / k1) e_theta^2 <= 0 along eq. 44."""
        return 0.5 * b * b + 0.5 * self.v_L * heading_error**2 / self.k1


@CONTROLLERS.register("path_following")
class PathFollowing(Controller):
    """Seed 003 eqs. 43-45: drive at v_L and steer with

        omega_c = v_L cos(e_theta) mu / (1 - mu b) - k1 b sin(e_theta)/e_theta - k2 e_theta

    The first term cancels the path's own turning (eq. 43), the rest is xi of eq. 44, so
    e_theta' = xi. For constant v_L > 0, V = b^2/2 + v_L e_theta^2/(2 k1) gives
    V' = -(v_L k2 / k1) e_theta^2 <= 0 (seed 003 prints xi without a v_L factor, which is why v_L
    enters V). Linearized: b'' + k2 b' + k1 v_L b = 0 (the defaults: s^2 + 2.8 s + 2, poles -1.4 +- 0.2i).

    Singularity: 1 - mu b is the distance to the centre of curvature over the radius; it reaches
    0 at the centre and the projection is undefined beyond. This controller CLAMPS it to at least
    ``min_denominator`` (it does not refuse), so omega_c stays bounded.
    """

    Params = PathFollowingParams
    description = "path following with curvature feed-forward mu/(1 - mu b)"
    seed_reference = "seed 003 eqs. 42-45"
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
