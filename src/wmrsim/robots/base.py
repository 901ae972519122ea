"""The robot interface the runner, inner loops and metrics rely on.

A Robot adapts one MJCF model. It is bound once to the compiled model (names resolved to indices)
and then reads pose and velocity from MjData, maps the pseudo-velocity (v, omega) to generalized
velocities (the S(q) of the kinematic model, Siciliano et al. ch. 11, over MuJoCo's whole qvel), and maps actuator inputs to
generalized forces (B). Nothing outside ``robots/`` knows how many wheels a robot has.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar

import mujoco
import numpy as np
from dm_control import mjcf

from wmrsim.kinematics import Pose, Twist, integrate_unicycle
from wmrsim.limits import CommandLimits
from wmrsim.registry import Registry
from wmrsim.resources import model_path

ROBOTS: Registry[type["Robot"]] = Registry("robot")


class Robot(ABC):
    """An MJCF robot with a free-floating base driven through its actuators."""

    name: ClassVar[str]
    model_file: ClassVar[str]
    description: ClassVar[str]
    default_limits: ClassVar[CommandLimits] = CommandLimits()

    def __init__(self) -> None:
        self.prefix = f"{self.name}/"
        self._bound = False

    # ----- building ---------------------------------------------------------------------------
    def mjcf_model(self) -> mjcf.RootElement:
        """A fresh copy of the robot's MJCF (``models/<model_file>``)."""
        return mjcf.from_path(str(model_path(self.model_file)))

    @property
    @abstractmethod
    def base_height(self) -> float:
        """Height [m] of the reference point P above the floor when the robot stands on it."""

    def bind(self, model: mujoco.MjModel, *, base_body: str) -> None:
        """Resolve names to indices in the compiled world. ``base_body`` carries the free joint."""
        body = model.body(base_body)
        jnt = int(model.body_jntadr[body.id])
        if jnt < 0 or model.jnt_type[jnt] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError(f"body {base_body!r} has no free joint")
        self.base_body_id = body.id
        self.free_qpos = int(model.jnt_qposadr[jnt])
        self.free_dof = int(model.jnt_dofadr[jnt])
        self.nv = model.nv
        self.nu = model.nu
        self._model = model
        self._bind_robot(model)
        self._bound = True

    @abstractmethod
    def _bind_robot(self, model: mujoco.MjModel) -> None:
        """Resolve the robot's own joints and actuators."""

    # ----- readout ----------------------------------------------------------------------------
    def pose(self, data: mujoco.MjData) -> Pose:
        """Pose (x, y, theta) of P from the free joint (yaw of the base quaternion)."""
        qpos = data.qpos
        a = self.free_qpos
        w, x, y, z = qpos[a + 3], qpos[a + 4], qpos[a + 5], qpos[a + 6]
        theta = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        return Pose(float(qpos[a]), float(qpos[a + 1]), theta)

    def body_velocity(self, data: mujoco.MjData, pose: Pose | None = None) -> tuple[float, float, float]:
        """(forward, lateral, yaw rate) of P: [m/s, m/s, rad/s]. Lateral is the slip (should be 0).

        ``pose``: the current pose if already read (saves reading it again).
        """
        theta = (pose or self.pose(data)).theta
        d = self.free_dof
        vx, vy = data.qvel[d], data.qvel[d + 1]
        c, s = math.cos(theta), math.sin(theta)
        return (c * vx + s * vy, -s * vx + c * vy, float(data.qvel[d + 5]))

    def twist(self, data: mujoco.MjData) -> Twist:
        """Measured (v, omega) of P."""
        v, _, omega = self.body_velocity(data)
        return Twist(v, omega)

    def is_upright(self, data: mujoco.MjData, *, min_cos: float = 0.5) -> bool:
        """False once the base's z axis tilts more than acos(min_cos) from vertical."""
        return bool(data.xmat[self.base_body_id][8] >= min_cos)

    @abstractmethod
    def joint_rates(self, data: mujoco.MjData) -> np.ndarray:
        """Rates of the actuated joints [rad/s], in actuator order (for power and energy)."""

    # ----- maps for the inner loops ------------------------------------------------------------
    @abstractmethod
    def velocity_map(self, data: mujoco.MjData, pose: Pose | None = None) -> np.ndarray:
        """S: (nv, 2) with qvel = S (v, omega) under rolling without slipping (``pose`` if read)."""

    @abstractmethod
    def velocity_map_rate(self, data: mujoco.MjData, twist: Twist, pose: Pose | None = None) -> np.ndarray:
        """S_dot (v, omega): (nv,), the part of qacc that comes from S changing with the pose."""

    @abstractmethod
    def input_map(self) -> np.ndarray:
        """B: (nv, nu), generalized force per unit actuator input."""

    @property
    @abstractmethod
    def actuator_dofs(self) -> np.ndarray:
        """(nu,) index of the dof each actuator drives."""

    @property
    @abstractmethod
    def input_limits(self) -> np.ndarray:
        """(nu, 2) lower and upper actuator inputs (e.g. wheel torques [N m])."""

    # ----- state setting and the kinematic plant ------------------------------------------------
    def set_pose(self, data: mujoco.MjData, pose: Pose) -> None:
        """Place P at ``pose`` on the floor, at rest."""
        a = self.free_qpos
        data.qpos[a : a + 3] = (pose.x, pose.y, self.base_height)
        half = 0.5 * pose.theta
        data.qpos[a + 3 : a + 7] = (math.cos(half), 0.0, 0.0, math.sin(half))
        data.qvel[:] = 0.0

    def set_twist(self, data: mujoco.MjData, twist: Twist) -> None:
        """Set qvel = S (v, omega): the robot rolls at ``twist`` without slipping."""
        data.qvel[:] = self.velocity_map(data) @ np.asarray(twist)

    def set_kinematic_state(self, data: mujoco.MjData, pose: Pose, twist: Twist, dt: float) -> None:
        """Kinematic plant bookkeeping: joints advance by S v dt, the base is put exactly at ``pose``.

        Keeps ``data.qpos`` meaningful (wheel angles included) for replay and rendering.
        """
        qvel = self.velocity_map(data) @ np.asarray(twist)
        mujoco.mj_integratePos(self._model, data.qpos, qvel, dt)
        a = self.free_qpos
        data.qpos[a : a + 3] = (pose.x, pose.y, self.base_height)
        half = 0.5 * pose.theta
        data.qpos[a + 3 : a + 7] = (math.cos(half), 0.0, 0.0, math.sin(half))
        data.qvel[:] = qvel

    def integrate(self, pose: Pose, twist: Twist, dt: float) -> Pose:
        """Kinematic plant: exact pose after dt [s] at constant twist (unicycle about P)."""
        return integrate_unicycle(pose, twist.v, twist.omega, dt)
