"""A third-party wmrsim controller: drive to the goal position, ignoring the goal heading.

    v = k_v rho cos(alpha),   omega = k_w alpha

rho [m] is the distance from P to the goal and alpha [rad] the goal's bearing in the robot frame
(the proportional "moving to a point" law; Corke, "Robotics, Vision and Control", ch. 4). The
cos(alpha) factor makes the robot back up instead of driving away when the goal is behind it.
"""

from __future__ import annotations

import math

from pydantic import Field

from wmrsim.controllers import CONTROLLERS, Controller, ControllerParams, Observation
from wmrsim.kinematics import Twist, polar_pose


class GoToGoalParams(ControllerParams):
    """Typed parameters: a scenario's ``controller`` keys, checked on load (unknown keys refused)."""

    k_v: float = Field(0.8, gt=0, description="speed gain k_v [1/s]")
    k_w: float = Field(2.0, gt=0, description="bearing gain k_w [1/s]")
    tolerance: float = Field(0.005, gt=0, description="distance [m] at which the robot stops")


@CONTROLLERS.register("example_go_to_goal")
class GoToGoal(Controller):
    """v = k_v rho cos(alpha), omega = k_w alpha; zero within ``tolerance`` of the goal."""

    Params = GoToGoalParams
    description = "example plugin: proportional go-to-goal (ignores the goal heading)"
    reference = "'Moving to a point': Corke, Robotics, Vision and Control, ch. 4"
    task_types = ("pose",)  # it reads Observation.goal, which pose tasks set

    def command(self, obs: Observation, t: float) -> Twist:
        p = self.params
        polar = polar_pose(obs.pose, obs.goal)
        if polar.rho < p.tolerance:
            return Twist(0.0, 0.0)
        return Twist(p.k_v * polar.rho * math.cos(polar.alpha), p.k_w * polar.alpha)
