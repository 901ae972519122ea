"""The inner-loop interface (DESIGN.md "The loop", step 2)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path
from typing import Any, ClassVar

import mujoco
import numpy as np
from pydantic import BaseModel, ConfigDict

from wmrsim.kinematics import Pose, Twist
from wmrsim.registry import Registry
from wmrsim.robots.base import Robot

INNER_LOOPS: Registry[type["InnerLoop"]] = Registry("inner loop")


class InnerLoopParams(BaseModel):
    """Base of every inner loop's typed parameters (frozen, unknown keys refused)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    def resolve_paths(self, base: Path) -> "InnerLoopParams":
        """These parameters with file paths resolved against ``base`` (the scenario's folder); raises
        ValueError for a file that cannot be used. Nothing to resolve by default."""
        return self

    def robot_problem(self, robot: str) -> str | None:
        """Why these parameters cannot drive robot ``robot`` (checked when a scenario loads); None if they can."""
        return None


class InnerLoop(ABC):
    """Maps (v_c, dv_c/dt) and the measured state to actuator inputs, at ``inner_loop.rate``
    (the runner holds the inputs between updates)."""

    Params: ClassVar[type[InnerLoopParams]] = InnerLoopParams
    description: ClassVar[str] = ""
    #: True for loops that need the MuJoCo plant (all but ``ideal``).
    needs_dynamics: ClassVar[bool] = True
    #: robot abilities the loop needs (``robots.base``: e.g. ``slip_model``); checked on load
    needs: ClassVar[frozenset[str]] = frozenset()

    def __init__(self, params: InnerLoopParams | None = None) -> None:
        self.params = params if params is not None else self.Params()
        #: [s] between updates (1 / inner_loop.rate), set by the runner before :meth:`reset`; None:
        #: every physics step
        self.period: float | None = None

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot, *,
              input_limits: np.ndarray | None = None) -> None:
        """Called once per case, after the world is built.

        ``input_limits`` (nu, 2) are the bounds the runner clips the inputs to (the scenario's
        ``limits.wheel_torque`` inside the actuators' ranges); default the robot's actuator ranges.
        """
        self.model, self.data, self.robot = model, data, robot
        self.input_limits = robot.input_limits if input_limits is None else np.asarray(input_limits, dtype=float)

    @abstractmethod
    def inputs(self, command: Twist, command_rate: Twist, measured: Twist, pose: Pose) -> np.ndarray:
        """Actuator inputs (nu,) before clipping, from v_c, dv_c/dt and the measured twist and pose.

        ``data`` holds the current positions and velocities (after mj_step1).
        """

    def step_inputs(self, v_c: float, omega_c: float, dv_c: float, domega_c: float, plant: Any) -> list[float]:
        """:meth:`inputs` in plain floats, as the runner calls it every physics step: the command
        (v_c, omega_c) [m/s, rad/s] and its rate; ``plant`` (a ``wmrsim.plants.MuJoCoPlant``)
        holds the measured state (``pose``, ``twist``; ``q``, ``qd``: qpos and qvel as lists).

        The default calls :meth:`inputs`; loops on the hot path override it with scalar code.
        """
        return np.asarray(self.inputs(Twist(v_c, omega_c), Twist(dv_c, domega_c), plant.twist, plant.pose),
                          dtype=float).tolist()

