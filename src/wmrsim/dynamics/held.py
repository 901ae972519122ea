"""Held inputs: the actuator inputs an outside agent set, held over the physics steps.

Not a scenario inner loop (it is not registered, so no YAML names it): ``wmrsim.env`` builds its
closed loop with one when its action is the raw actuator inputs (``action="inputs"``), sets the
inputs once per control period and the loop applies them, clipped to their limits by the plant,
at every physics step of the period (a zero-order hold).
"""

from __future__ import annotations

import mujoco
import numpy as np

from wmrsim.dynamics.base import InnerLoop
from wmrsim.kinematics import Pose, Twist
from wmrsim.robots.base import Robot


class HeldInputs(InnerLoop):
    """Returns the inputs last :meth:`hold` gave (actuator order; wheel torques [N m], steering
    torque [N m] or servo set point [rad]), whatever the command; zero until the first one."""

    description = "actuator inputs set from outside, held over the control period (wmrsim.env)"

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot, *,
              input_limits: np.ndarray | None = None) -> None:
        super().reset(model, data, robot, input_limits=input_limits)
        self.held = np.zeros(model.nu)

    def hold(self, inputs: np.ndarray) -> None:
        """Hold ``inputs`` (nu,) from now on; the plant clips them to ``input_limits``."""
        values = np.asarray(inputs, dtype=float).reshape(-1)
        if values.shape != self.held.shape:
            raise ValueError(f"expected {self.held.size} actuator inputs, got {values.size}")
        self.held = values.copy()

    def inputs(self, command: Twist, command_rate: Twist, measured: Twist, pose: Pose) -> np.ndarray:
        return self.held.copy()
