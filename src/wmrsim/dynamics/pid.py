"""Per-joint speed PI baseline: no model of the robot at all.

The commanded twist is mapped to actuated-joint rates through S (rolling without slipping) and each
actuator runs tau_i = k_p e_i + k_i integral(e_i) on its joint-rate error e_i [rad/s], with the
integral frozen while the input saturates (anti-windup) at the limits actually applied: the
actuator ranges narrowed by the scenario's ``limits.wheel_torque``.
"""

from __future__ import annotations

import mujoco
import numpy as np
from pydantic import Field

from wmrsim.dynamics.base import INNER_LOOPS, InnerLoop, InnerLoopParams
from wmrsim.kinematics import Pose, Twist
from wmrsim.robots.base import Robot


class PIDParams(InnerLoopParams):
    k_p: float = Field(1.0, ge=0, description="proportional gain [N m s/rad]")
    k_i: float = Field(10.0, ge=0, description="integral gain [N m/rad]")


@INNER_LOOPS.register("pid")
class SpeedPI(InnerLoop):
    """Per-wheel speed PI on the wheel rates that realise v_c (baseline for computed torque)."""

    Params = PIDParams
    description = "per-wheel speed PI with anti-windup (model-free baseline)"

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot, *,
              input_limits: np.ndarray | None = None) -> None:
        super().reset(model, data, robot, input_limits=input_limits)
        self._integral = np.zeros(model.nu)
        self._dt = model.opt.timestep
        self._dofs = robot.actuator_dofs

    def inputs(self, command: Twist, command_rate: Twist, measured: Twist, pose: Pose) -> np.ndarray:
        target = (self.robot.velocity_map(self.data, pose) @ np.asarray(command))[self._dofs]
        error = target - self.data.qvel[self._dofs]
        tau = self.params.k_p * error + self.params.k_i * self._integral
        # freeze the integral where the input is clipped to the limits the runner applies
        free = (tau > self.input_limits[:, 0]) & (tau < self.input_limits[:, 1])
        self._integral += np.where(free, error * self._dt, 0.0)
        return tau
