"""Pose regulation: the polar-coordinate law and go-to-point.

The polar (rho, alpha, beta) parking law is due to Aicardi, Casalino, Bicchi and Balestrino
(1995, "Closed loop steering of unicycle-like vehicles via Lyapunov techniques") and Astolfi
(1999, "Exponential stabilization of a wheeled mobile robot via discontinuous control"); its
linear form, stability conditions and the gains k = (3, 8, -1.5) are those of Siegwart and
Nourbakhsh, "Introduction to Autonomous Mobile Robots", ch. 3 ("Kinematic position control").
"""

from __future__ import annotations

import math

from pydantic import Field

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerContext, ControllerParams, Observation
from wmrsim.kinematics import Pose, Twist, polar_pose, pose_error_in_robot_frame, wrap_angle


SIEGWART_GAINS = "Siegwart & Nourbakhsh, Introduction to Autonomous Mobile Robots, ch. 3: the example gains k = (3, 8, -1.5)"


class PolarPoseParams(ControllerParams):
    k_rho: float = Field(3.0, description="distance gain [1/s]", json_schema_extra={"source": SIEGWART_GAINS})
    k_alpha: float = Field(8.0, description="bearing gain [1/s]", json_schema_extra={"source": SIEGWART_GAINS})
    k_beta: float = Field(-1.5, description="goal-heading gain [1/s]", json_schema_extra={"source": SIEGWART_GAINS})
    rho_terminal: float = Field(
        0.005, gt=0, description="distance [m] below which the terminal (heading) phase takes over"
    )
    k_heading: float = Field(3.0, gt=0, description="heading gain of the terminal phase [1/s]")

    def violated_conditions(self) -> list[str]:
        """Local exponential stability needs k_rho > 0, k_beta < 0, k_alpha - k_rho > 0 (Siegwart & Nourbakhsh,
        "Kinematic position control", from the linearized closed loop)."""
        broken = []
        if not self.k_rho > 0:
            broken.append(f"k_rho > 0 (got k_rho={self.k_rho})")
        if not self.k_beta < 0:
            broken.append(f"k_beta < 0 (got k_beta={self.k_beta})")
        if not self.k_alpha - self.k_rho > 0:
            broken.append(f"k_alpha - k_rho > 0 (got {self.k_alpha} - {self.k_rho} = {self.k_alpha - self.k_rho})")
        return broken


@CONTROLLERS.register("polar_pose")
class PolarPose(Controller):
    """Polar pose controller v = k_rho rho, omega = k_alpha alpha + k_beta beta.

    Siegwart & Nourbakhsh, "Introduction to Autonomous Mobile Robots", ch. 3 ("Kinematic position
    control", gains (3, 8, -1.5)), after Aicardi et al. 1995 and Astolfi 1999; the closed loop
    rho' = -k_rho rho cos(alpha), alpha' = k_rho sin(alpha) - k_alpha alpha - k_beta beta,
    beta' = -k_rho sin(alpha) is locally exponentially stable for k_rho > 0, k_beta < 0,
    k_alpha - k_rho > 0.

    Direction. The direction of travel is chosen once, at reset, from the start pose: forward when
    the goal bearing alpha lies in I1 = (-pi/2, pi/2], backward when it lies in I2 (Siegwart &
    Nourbakhsh's remark). Backward, the law runs on the robot with its x axis reversed: alpha and beta are
    measured for heading theta + pi and v = -k_rho rho. A robot facing straight away from the goal
    (alpha = +-pi) therefore starts backward with alpha = 0: nothing jumps at +-pi. The tie at the
    interval edge (|alpha| = pi/2 within 1e-9 rad) goes forward, whatever the sign of zero.

    Terminal phase. The polar coordinates are undefined at rho = 0 (Astolfi 1999), and alpha
    becomes noise-driven as rho -> 0. Once rho < rho_terminal the controller latches into a
    terminal phase until rho exceeds 2 rho_terminal: v = k_rho e_1 (the signed distance to the goal
    along the robot's heading) and omega = k_heading (theta_goal - theta). Both are smooth at the goal.
    """

    Params = PolarPoseParams
    description = "polar-coordinate pose regulation with backward mode and terminal heading phase"
    reference = ("Aicardi et al. 1995 / Astolfi 1999 polar (rho, alpha, beta) law; conditions and gains "
                 "k=(3, 8, -1.5): Siegwart & Nourbakhsh, Introduction to Autonomous Mobile Robots, ch. 3")
    task_types = ("pose",)
    needs = frozenset({"turn_in_place"})

    def reset(self, context: ControllerContext) -> None:
        super().reset(context)
        alpha0 = polar_pose(context.start, context.goal).alpha
        self.direction = -1.0 if math.cos(alpha0) < -1e-9 else 1.0
        self.terminal = False

    def command(self, obs: Observation, t: float) -> Twist:
        p = self.params
        goal = obs.goal
        rho = math.hypot(goal.x - obs.pose.x, goal.y - obs.pose.y)
        if self.terminal and rho > 2.0 * p.rho_terminal:
            self.terminal = False
        elif rho < p.rho_terminal:
            self.terminal = True
        if self.terminal:
            e1, _, e3 = pose_error_in_robot_frame(obs.pose, goal)
            return Twist(p.k_rho * e1, p.k_heading * e3)
        pose, target = obs.pose, goal
        if self.direction < 0:
            pose = Pose(pose.x, pose.y, wrap_angle(pose.theta + math.pi))
            target = Pose(goal.x, goal.y, wrap_angle(goal.theta + math.pi))
        polar = polar_pose(pose, target)
        return Twist(self.direction * p.k_rho * polar.rho, p.k_alpha * polar.alpha + p.k_beta * polar.beta)


class GoToPointParams(ControllerParams):
    k_v: float = Field(0.5, gt=0, description="speed gain [1/s]")
    k_h: float = Field(4.0, gt=0, description="heading gain [1/s]")
    tolerance: float = Field(0.005, gt=0, description="distance [m] at which the robot stops")


@CONTROLLERS.register("go_to_point")
class GoToPoint(Controller):
    """Steer to a point: v = K_v rho, omega = K_h (atan2(y_g - y, x_g - x) - theta).

    "Moving to a point" (Corke, "Robotics, Vision and Control", ch. 4).

    The heading error, wrapped to (-pi, pi], is what the gain K_h multiplies. The goal heading is ignored; the robot stops within ``tolerance``.
    """

    Params = GoToPointParams
    description = "steer to a goal position, ignoring the goal heading"
    reference = "'Moving to a point': Corke, Robotics, Vision and Control, ch. 4"
    task_types = ("pose",)
    needs = frozenset({"turn_in_place"})

    def command(self, obs: Observation, t: float) -> Twist:
        p = self.params
        dx, dy = obs.goal.x - obs.pose.x, obs.goal.y - obs.pose.y
        rho = math.hypot(dx, dy)
        if rho < p.tolerance:
            return Twist(0.0, 0.0)
        heading_error = wrap_angle(math.atan2(dy, dx) - obs.pose.theta)
        return Twist(p.k_v * rho * max(math.cos(heading_error), 0.0), p.k_h * heading_error)
