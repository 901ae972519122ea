"""The robot interface the runner, inner loops and metrics rely on.

A Robot adapts one MJCF model. It is bound once to the compiled model (names resolved to indices)
and then reads pose and velocity from MjData, maps its pseudo-velocities nu ((v, omega) for the
differential drive, (v, phi_dot) for the car) to generalized velocities (the S(q) of the kinematic
model, Siciliano et al. ch. 11, over MuJoCo's whole qvel), and maps actuator inputs to generalized
forces (B). It also maps the universal command (v, omega) to its own inputs and describes what it
can do (:class:`Capabilities`, ``abilities``, ``input_kinds``). Nothing outside ``robots/`` knows
how many wheels a robot has or whether it steers.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import mujoco
import numpy as np
from dm_control import mjcf

from wmrsim.kinematics import Pose, Twist, integrate_unicycle
from wmrsim.limits import CommandLimits
from wmrsim.registry import Registry
from wmrsim.resources import model_path

ROBOTS: Registry[type["Robot"]] = Registry("robot")

#: abilities a robot may have and a controller may need (checked when a scenario loads)
TURN_IN_PLACE = "turn_in_place"
WHEEL_PAIR = "wheel_pair"
FRONT_AXLE = "front_axle"  # a steered front axle a wheelbase ahead of P (Stanley's cross-track point)
SLIP_MODEL = "slip_model"  # a kinematic model of the tyres' sliding (Robot.contact_slip_map)
#: input kinds: what one actuator input is, so that limits apply per kind
WHEEL_TORQUE = "wheel_torque"
STEERING_TORQUE = "steering_torque"
STEERING_ANGLE = "steering_angle"  # the set point of a position servo [rad], not a torque


@dataclass(frozen=True)
class Capabilities:
    """What a robot can do and the geometry controllers may use (the robot-generic context).

    min_turning_radius [m] (0 when it can turn in place); wheel_radius [m] and half_track [m] of
    a differential wheel pair (None where there is none); wheelbase [m], steering_limit [rad] and
    steering_rate_limit [rad/s] of a steered robot (None otherwise).
    """

    can_turn_in_place: bool
    min_turning_radius: float
    wheel_radius: float | None = None
    half_track: float | None = None
    wheelbase: float | None = None
    steering_limit: float | None = None
    steering_rate_limit: float | None = None

    @property
    def max_curvature(self) -> float:
        """Largest |omega / v| [1/m] the robot can drive: 1 / min_turning_radius (inf in place)."""
        return math.inf if self.min_turning_radius <= 0.0 else 1.0 / self.min_turning_radius


class Robot(ABC):
    """An MJCF robot with a free-floating base driven through its actuators."""

    name: ClassVar[str]
    model_file: ClassVar[str]
    description: ClassVar[str]
    default_limits: ClassVar[CommandLimits] = CommandLimits()
    #: what the robot can do (``TURN_IN_PLACE``, ``WHEEL_PAIR``); controllers' ``needs`` must be in it
    abilities: ClassVar[frozenset[str]] = frozenset()
    #: the kind of each actuator input, in actuator order (``WHEEL_TORQUE``, ``STEERING_TORQUE``)
    input_kinds: ClassVar[tuple[str, ...]] = ()
    #: the geoms that touch the floor as tyres, priority 1 over the floor (a scenario's ``surface``
    #: sets their sliding friction: world.apply_surface; its patches: disturbances.FrictionPatches)
    tyres: ClassVar[tuple[str, ...]] = ()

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

    def _in_subtree(self, model: mujoco.MjModel, body: int) -> bool:
        """Whether body id ``body`` is the robot's base or below it (part of the robot)."""
        while body > 0:
            if body == self.base_body_id:
                return True
            body = model.body_parentid[body]
        return False

    def _at_identity(self, model: mujoco.MjModel) -> mujoco.MjData:
        """Fresh MjData with the base at the world origin, unrotated, and kinematics computed
        (where the adapters read masses, inertias and geometry)."""
        data = mujoco.MjData(model)
        a = self.free_qpos
        data.qpos[a : a + 7] = (0, 0, 0, 1, 0, 0, 0)
        mujoco.mj_kinematics(model, data)
        return data

    @property
    @abstractmethod
    def capabilities(self) -> Capabilities:
        """Geometry and abilities of the bound robot (for ``ControllerContext``)."""

    # ----- the command: universal (v, omega) -> this robot's pseudo-velocities -----------------
    def reset_command(self) -> None:
        """Forget the command mapping's state (called at the start of each case)."""

    def update_command(self, command: Twist, dt: float) -> bool:
        """Advance the command mapping by one physics step dt [s]; True if it saturated the command.

        The differential drive realises any (v, omega) directly: nothing to do.
        """
        return False

    def velocity_target(self, command: Twist, command_rate: Twist) -> tuple[np.ndarray, np.ndarray]:
        """(nu_c, dnu_c/dt): the pseudo-velocity target the inner loop tracks, and its rate.

        For robots whose pseudo-velocities are (v, omega) this is the command itself. Call
        :meth:`update_command` first in each step.
        """
        return np.asarray(command), np.asarray(command_rate)

    def position_target(self) -> tuple[np.ndarray, np.ndarray]:
        """(indices into nu, target positions): pseudo-velocities that are rates of a position with an
        angle target (a steering angle). Empty for robots without one."""
        return np.zeros(0, dtype=int), np.zeros(0)

    def positions(self, data: mujoco.MjData) -> np.ndarray:
        """Measured positions of :meth:`position_target`'s components (empty without one)."""
        return np.zeros(0)

    def pseudo_velocity(self, data: mujoco.MjData, twist: Twist) -> np.ndarray:
        """Measured pseudo-velocities nu, given the measured twist (identity for (v, omega) robots)."""
        return np.asarray(twist)

    def kinematic_pseudo_velocity(self, command: Twist) -> np.ndarray:
        """nu of the kinematic plant, which realises the (mapped) command exactly."""
        return np.asarray(command)

    def kinematic_twist(self, command: Twist) -> Twist:
        """The twist the kinematic plant realises for ``command`` (after :meth:`update_command`)."""
        return command

    def servo_inputs(self) -> tuple[np.ndarray, np.ndarray]:
        """(actuator indices, set points) of inputs that are position-servo set points, not torques.

        Inner loops pass these through and compute torques for the others only. Empty by default.
        """
        return np.zeros(0, dtype=int), np.zeros(0)

    def input_torques(self, data: mujoco.MjData, inputs: np.ndarray) -> np.ndarray:
        """The torque [N m] each actuator applies for ``inputs`` (recorded, and scored by effort,
        peak_torque and energy): the inputs themselves for torque motors."""
        return inputs

    def torque_limits(self, input_limits: np.ndarray) -> np.ndarray:
        """(nu, 2) limits of :meth:`input_torques` [N m], given the (clipped) input limits."""
        return input_limits

    def actuator_rates(self, qvel: np.ndarray) -> np.ndarray:
        """Rates of the actuated transmissions [rad/s], in actuator order, for a qvel vector."""
        return qvel[self.actuator_dofs]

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

    def joint_rates(self, data: mujoco.MjData) -> np.ndarray:
        """Rates of the actuated joints [rad/s], in actuator order (for power and energy)."""
        return self.actuator_rates(data.qvel)

    # ----- odometry (wmrsim.sensing) -----------------------------------------------------------
    def encoder_angles(self, data: mujoco.MjData) -> np.ndarray:
        """Angles [rad] of the wheels the robot's encoders read (unwrapped joint angles)."""
        raise NotImplementedError(f"robot {self.name!r} has no wheel encoders for odometry")

    def steering_reading(self, data: mujoco.MjData) -> float | None:
        """The steering angle [rad] an odometer reads, or None for a robot that does not steer."""
        return None

    def odometry_increment(self, wheel_increments: np.ndarray, steering: float | None) -> tuple[float, float]:
        """(ds [m], dtheta [rad]) of P from the encoder wheels' angle increments [rad] over one
        sample and the mean steering angle over it (None without steering)."""
        raise NotImplementedError(f"robot {self.name!r} has no odometry model")

    # ----- maps for the inner loops ------------------------------------------------------------
    @abstractmethod
    def velocity_map(self, data: mujoco.MjData, pose: Pose | None = None) -> np.ndarray:
        """S: (nv, 2) with qvel = S nu under rolling without slipping (``pose`` if read).

        nu are the robot's pseudo-velocities: (v, omega) for the differential drive.
        """

    @abstractmethod
    def velocity_map_rate(self, data: mujoco.MjData, nu: np.ndarray, pose: Pose | None = None) -> np.ndarray:
        """S_dot nu: (nv,), the part of qacc that comes from S changing with the configuration."""

    def reduced_model(self, data: mujoco.MjData, nu: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Optional closed-form (Mbar, Vbar nu + Fbar, Bbar) from the robot's parameters; None without one."""
        return None

    def contact_slip_map(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The sliding the robot's kinematic model implies at its ground contacts, or None where the
        model assumes rolling without slipping.

        (J, N, geoms): J (n, 2, n_nu) with each contact's sliding velocity (longitudinal, lateral, in
        the robot frame) [m/s] = J_i nu; N (n,) the contacts' static normal loads [N]; the ids of
        the n contact geoms. Friction-aware inner loops read this; nothing else needs it.
        """
        return None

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
