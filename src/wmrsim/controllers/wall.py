"""Wall following with a critically damped PD law on the linearized lateral error.

The design is the classic one for lateral control about a straight line: linearize the unicycle's
distance error about the wall direction (as for trajectory tracking by approximate linearization,
Siciliano et al., "Robotics: Modelling, Planning and Control", ch. 11) and place both poles.
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import Field, model_validator

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerParams, Observation
from wmrsim.kinematics import Twist


class WallFollowerParams(ControllerParams):
    v0: float = Field(0.3, gt=0, description="constant forward speed v0 [m/s]")
    k2: float = Field(1.0, description="stiffness k2 of e'' + k1 e' + k2 e = 0 [1/s^2] (natural frequency sqrt(k2))")
    k1: float | None = Field(
        None, description="damping k1 [1/s]; left out: sqrt(4 k2), critical damping"
    )

    @model_validator(mode="before")
    @classmethod
    def _critical_damping(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("k1") is None:
            k2 = data.get("k2", cls.model_fields["k2"].default)
            if isinstance(k2, (int, float)) and not isinstance(k2, bool):
                data = {**data, "k1": math.sqrt(4.0 * max(k2, 0.0))}
        return data

    def violated_conditions(self) -> list[str]:
        """e'' + k1 e' + k2 e = 0 is asymptotically stable iff k1 > 0 and k2 > 0 (Hurwitz)."""
        broken = []
        if not self.k2 > 0:
            broken.append(f"k2 > 0 (got k2={self.k2})")
        if self.k1 is None or not self.k1 > 0:
            broken.append(f"k1 > 0 (got k1={self.k1}; left out it is sqrt(4 max(k2, 0)))")
        return broken

    @property
    def damping_ratio(self) -> float:
        """zeta = k1 / (2 sqrt(k2)) [-]: 1 is critical damping, below 1 overshoots."""
        return self.k1 / (2.0 * math.sqrt(self.k2))


@CONTROLLERS.register("wall_follower")
class WallFollower(Controller):
    """Wall follower: v = v0, omega = -k1 psi - sigma k2 e / v0, with k1 = sqrt(4 k2).

    Derivation (a PD design on the linearized lateral dynamics). Put the wall on the
    x axis, the robot on its left at y = d (the wall on the robot's right), heading psi relative to
    the wall. With e = d - r (r the set distance) and v = v0:
        e' = v0 sin(psi) ~ v0 psi,   e'' = v0 cos(psi) omega ~ v0 omega.
    Asking for the "damped spring" e'' + k1 e' + k2 e = 0 gives v0 omega = -k1 v0 psi - k2 e, i.e.
    omega = -k1 psi - (k2 / v0) e, a PD law. The error poles are the roots of
    s^2 + k1 s + k2; k1^2 = 4 k2 is critical damping (double pole at -sqrt(k2), no overshoot), the
    default here. A slightly under-damped k1 < sqrt(4 k2) responds faster, with some overshoot.
    With the wall on the robot's left the picture is mirrored (e' = -v0 sin psi), which flips the
    sign of the e term: sigma = +1 for a wall on the right, -1 on the left.

    Sign convention: psi = heading - wall direction, counter-clockwise positive; e > 0 when the
    robot is farther from the wall than the set distance. The controller reads ``obs.reference``
    (a :class:`wmrsim.tasks.wall.WallReading`: distance, angle, side, desired distance); the
    linearization holds for small psi, which the law keeps small for moderate e / v0.
    """

    Params = WallFollowerParams
    description = "wall following with the critically damped PD law (k1 = sqrt(4 k2))"
    reference = ("PD law on the linearized lateral error e'' = v0 omega, critically damped (derived in "
                 "wmrsim.controllers.wall); cf. Siciliano et al., ch. 11, approximate linearization")
    task_types = ("wall",)

    def command(self, obs: Observation, t: float) -> Twist:
        reading = obs.reference
        p = self.params
        sigma = 1.0 if reading.side == "right" else -1.0
        e = reading.distance - reading.desired_distance
        return Twist(p.v0, -p.k1 * reading.angle - sigma * p.k2 * e / p.v0)
