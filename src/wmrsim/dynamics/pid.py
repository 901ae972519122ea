"""Per-actuator PI baseline: no model of the robot at all.

The commanded twist is mapped to the robot's pseudo-velocity target nu_c (``Robot.velocity_target``)
and through S (rolling without slipping) to the rates of the actuated transmissions; each
wheel-torque input runs tau_i = k_p e_i + k_i integral(e_i) on its rate error e_i [rad/s], with
the integral frozen while the input saturates (anti-windup) at the limits actually applied: the
actuator ranges narrowed by the scenario's ``limits.wheel_torque``. A steering-torque input tracks
an angle instead: tau = steer_k_p (phi_c - phi) + steer_k_d (phi_dot_c - phi_dot), a PD servo; a
position-servo input gets its set point.
"""

from __future__ import annotations

import mujoco
import numpy as np
from pydantic import Field

from wmrsim.dynamics.base import INNER_LOOPS, InnerLoop, InnerLoopParams
from wmrsim.kinematics import Pose, Twist
from wmrsim.robots.base import STEERING_TORQUE, Robot


class PIDParams(InnerLoopParams):
    k_p: float = Field(1.0, ge=0, description="proportional gain [N m s/rad]")
    k_i: float = Field(10.0, ge=0, description="integral gain [N m/rad]")
    steer_k_p: float = Field(1.0, ge=0, description="steering angle gain [N m/rad] (robots with a steering input)")
    steer_k_d: float = Field(0.06, ge=0, description="steering rate gain [N m s/rad] (robots with a steering input)")


@INNER_LOOPS.register("pid")
class SpeedPI(InnerLoop):
    """Per-wheel speed PI on the rates that realise v_c, PD on a steering angle (baseline for computed torque)."""

    Params = PIDParams
    description = "per-wheel speed PI with anti-windup, steering-angle PD (model-free baseline)"

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot, *,
              input_limits: np.ndarray | None = None) -> None:
        super().reset(model, data, robot, input_limits=input_limits)
        self._integral = np.zeros(model.nu)
        self._dt = self.period if self.period is not None else model.opt.timestep
        self._angle = np.array([kind == STEERING_TORQUE for kind in robot.input_kinds], dtype=bool)

    def inputs(self, command: Twist, command_rate: Twist, measured: Twist, pose: Pose) -> np.ndarray:
        robot = self.robot
        nu_c, _ = robot.velocity_target(command, command_rate)
        target = robot.actuator_rates(robot.velocity_map(self.data, pose) @ nu_c)
        error = target - robot.actuator_rates(self.data.qvel)
        tau = self.params.k_p * error + self.params.k_i * self._integral
        if self._angle.any():
            _, angle_target = robot.position_target()
            angle_error = angle_target - robot.positions(self.data)
            tau[self._angle] = self.params.steer_k_p * angle_error + self.params.steer_k_d * error[self._angle]
        servo, set_points = robot.servo_inputs()
        tau[servo] = set_points  # position servos get their set points
        # freeze the integral where the input is clipped to the limits the runner applies
        free = (tau > self.input_limits[:, 0]) & (tau < self.input_limits[:, 1]) & ~self._angle
        free[servo] = False
        self._integral += np.where(free, error * self._dt, 0.0)
        return tau
