"""The two plants behind one small interface, so that ``runner.simulate`` reads the same for both.

Each physics step the runner calls ``sense`` (measure the state, or say why it diverged), then
``actuate`` with the shaped command (inputs, clipping, joint rates), records, then ``advance``.

- :class:`MuJoCoPlant`: ``mj_step1`` (positions, velocities, M, bias of the current state), the
  robot's readout, the inner loop's inputs clipped to their limits, ``mj_step2``.
- :class:`KinematicPlant`: perfect velocity tracking, the robot moves at the (mapped) command over
  [t, t + dt] and its pose is integrated exactly (the unicycle; the kinematic car at its steering
  angle); ``data.qpos`` is kept meaningful (wheels, steering) for replay.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import mujoco
import numpy as np

from wmrsim.actuators import MotorModel
from wmrsim.disturbances import FrictionPatches, Pushes
from wmrsim.dynamics.base import InnerLoop
from wmrsim.kinematics import Pose, Twist
from wmrsim.limits import CommandLimits
from wmrsim.robots.base import Robot

#: a case diverges when |v| or |omega| exceed this multiple of their command limits
RUNAWAY_FACTOR = 5.0
#: MuJoCo warnings that mean it reset an unstable simulation
_BAD_STATE_WARNINGS = [
    ("bad qacc", mujoco.mjtWarning.mjWARN_BADQACC),
    ("bad qvel", mujoco.mjtWarning.mjWARN_BADQVEL),
    ("bad qpos", mujoco.mjtWarning.mjWARN_BADQPOS),
]


@dataclass
class Actuation:
    """What one step applied: torques [N m] per actuator (recorded and scored), whether any input
    or the command was limited, and the actuated joints' rates [rad/s]."""

    torques: np.ndarray
    saturated: bool
    joint_rates: np.ndarray


class PlantDiverged(Exception):
    """The plant's state is unusable (``reason``); ``steps_done`` steps were recorded."""

    def __init__(self, reason: str, *, advanced: bool = False) -> None:
        super().__init__(reason)
        self.reason, self.advanced = reason, advanced


class SimPlant(ABC):
    """A plant the runner steps: holds the measured pose, twist and lateral (sideways) velocity of P."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot, start: Pose) -> None:
        self.model, self.data, self.robot = model, data, robot
        self.pose, self.twist, self.lateral = start, Twist(0.0, 0.0), 0.0

    @abstractmethod
    def sense(self) -> str | None:
        """Measure the state at the start of the step; the reason it diverged, or None."""

    @abstractmethod
    def actuate(self, command: Twist, rate: Twist, command_limited: bool) -> Actuation:
        """Apply the command (v_c, with dv_c/dt ``rate``); raises :class:`PlantDiverged`."""

    @abstractmethod
    def advance(self, command: Twist, dt: float) -> None:
        """Move to the next step; raises :class:`PlantDiverged` when the simulator reset itself."""


class MuJoCoPlant(SimPlant):
    """Rigid-body dynamics: the inner loop's inputs drive MuJoCo."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot, start: Pose, *,
                 inner: InnerLoop, input_limits: np.ndarray, limits: CommandLimits,
                 motor: MotorModel | None = None, friction: FrictionPatches | None = None,
                 pushes: Pushes | None = None) -> None:
        super().__init__(model, data, robot, start)
        self.inner, self.limits = inner, limits
        self.low, self.high = input_limits[:, 0], input_limits[:, 1]
        #: optional realism (docs/robustness.md): motor dynamics, floor friction per region, pushes
        self.motor, self.friction, self.pushes = motor, friction, pushes

    def sense(self) -> str | None:
        if self.friction is not None:  # the wheels' friction where they stand, before the contacts
            self.friction.update_from(self.data)
        mujoco.mj_step1(self.model, self.data)
        robot = self.robot
        self.pose = robot.pose(self.data)
        forward, self.lateral, yaw_rate = robot.body_velocity(self.data, self.pose)
        self.twist = Twist(forward, yaw_rate)
        return self._state_problem()

    def _state_problem(self) -> str | None:
        """Why the MuJoCo state counts as diverged (NaN, tipped over, runaway), or None."""
        pose, twist, limits = self.pose, self.twist, self.limits
        if not math.isfinite(twist.v + twist.omega + pose.x + pose.y + pose.theta):
            return "state is not finite (NaN or inf)"
        if not self.robot.is_upright(self.data):
            return "robot tipped over (base tilted more than 60 degrees)"
        if abs(twist.v) > RUNAWAY_FACTOR * limits.v_max or abs(twist.omega) > RUNAWAY_FACTOR * limits.omega_max:
            return (f"runaway state (v={twist.v:.3g} m/s, omega={twist.omega:.3g} rad/s beyond "
                    f"{RUNAWAY_FACTOR:g}x the limits)")
        return None

    def actuate(self, command: Twist, rate: Twist, command_limited: bool) -> Actuation:
        raw = self.inner.inputs(command, rate, self.twist, self.pose)
        if not math.isfinite(float(np.sum(raw))):
            raise PlantDiverged(f"inner loop returned non-finite inputs {raw.tolist()}")
        tau = np.clip(raw, self.low, self.high)
        saturated = command_limited or not np.array_equal(tau, raw)
        if self.motor is not None:
            tau, clipped = self.motor.apply(tau, self.robot.joint_rates(self.data))
            saturated = saturated or clipped
        self.data.ctrl[:] = tau
        return Actuation(self.robot.input_torques(self.data, tau), saturated, self.robot.joint_rates(self.data))

    def advance(self, command: Twist, dt: float) -> None:
        t = self.data.time
        if self.pushes is not None:
            self.pushes.apply(self.data, t)
        mujoco.mj_step2(self.model, self.data)
        if self.data.time < t:  # MuJoCo resets the state (time included) when it goes unstable
            bad = ", ".join(name for name, w in _BAD_STATE_WARNINGS if self.data.warning[w].number > 0)
            raise PlantDiverged(f"MuJoCo found an unstable state ({bad or 'unknown'}) and reset it", advanced=True)


class KinematicPlant(SimPlant):
    """Perfect velocity tracking: q' = S(q) nu_c, integrated exactly; no actuator inputs."""

    def sense(self) -> str | None:
        return None

    def actuate(self, command: Twist, rate: Twist, command_limited: bool) -> Actuation:
        robot = self.robot
        self.twist = robot.kinematic_twist(command)  # the robot moves at the mapped v_c over [t, t + dt]
        qvel = robot.velocity_map(self.data, self.pose) @ robot.kinematic_pseudo_velocity(command)
        rates = robot.actuator_rates(qvel)
        return Actuation(np.zeros(self.model.nu), command_limited, rates)

    #: qpos and qvel indices of the task's free bodies (a ball), which stay physical: set by the runner
    world_q: np.ndarray = np.zeros(0, dtype=int)
    world_v: np.ndarray = np.zeros(0, dtype=int)

    def advance(self, command: Twist, dt: float) -> None:
        self.pose = self.robot.integrate(self.pose, self.twist, dt)
        if len(self.world_v):  # step the physics for the free bodies, then put the robot back
            robot_q = self.data.qpos.copy()
            mujoco.mj_step(self.model, self.data)
            moved_q, moved_v = self.data.qpos[self.world_q], self.data.qvel[self.world_v]
            self.data.qpos[:] = robot_q
            self.robot.set_kinematic_state(self.data, self.pose, self.twist, dt)
            self.data.qpos[self.world_q], self.data.qvel[self.world_v] = moved_q, moved_v
        else:
            self.robot.set_kinematic_state(self.data, self.pose, self.twist, dt)
