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

import copy
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import mujoco
import numpy as np

from wmrsim.kinematics import Pose, Twist, integrate_unicycle
from wmrsim.limits import CommandLimits
from wmrsim.registry import Registry
from wmrsim.resources import model_path

if TYPE_CHECKING:
    from wmrsim.dynamics.model_error import ModelError

ROBOTS: Registry[type["Robot"]] = Registry("robot")

#: abilities a robot may have and a controller may need (checked when a scenario loads)
TURN_IN_PLACE = "turn_in_place"
WHEEL_PAIR = "wheel_pair"
FRONT_AXLE = "front_axle"  # a steered front axle a wheelbase ahead of P (Stanley's cross-track point)
SLIP_MODEL = "slip_model"  # a kinematic model of the tyres' sliding (Robot.contact_slip_map)
SINGLE_TRACK = "single_track"  # a car whose lateral dynamics the single-track model describes (Robot.single_track)
#: [rad/s] the smoothed sign of the regressors' Coulomb friction (``Robot.regressor``)
COULOMB_EPS = 0.01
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
    #: the axle ("front" or "rear") of each tyre, in ``tyres`` order: per-axle tyre parameters
    tyre_axles: ClassVar[tuple[str, ...]] = ()
    #: the robot's tyre model and its parameters (``wmrsim.tyres.TyreSpec`` fields; docs/tyres.md)
    tyre_defaults: ClassVar[dict] = {}
    #: the geared DC motor of each wheel-torque input (``wmrsim.actuators.ActuatorSpec`` fields;
    #: docs/drivetrain.md cites each value)
    drive_defaults: ClassVar[dict] = {}
    #: the pseudo-velocities are (v, omega) themselves, with no angle target (the inner loops' fast
    #: path then skips nu_target, measured_nu and angle_target)
    nu_is_twist: ClassVar[bool] = False
    #: S^T B does not depend on the state (S is constant on the actuated dofs)
    constant_input_gains: ClassVar[bool] = False

    def __init__(self) -> None:
        self.prefix = f"{self.name}/"
        self._bound = False

    # ----- building ---------------------------------------------------------------------------
    def mjcf_model(self) -> mujoco.MjSpec:
        """A fresh ``mujoco.MjSpec`` of the robot's MJCF (``models/<model_file>``), for ``world.build_world``
        to attach under the prefix ``<name>/``; a subclass may edit it (a servo in place of a motor)."""
        return mujoco.MjSpec.from_file(str(model_path(self.model_file)))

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

    # ----- model error: the inner loop's perturbed copy ----------------------------------------
    def model_parameters(self) -> dict[str, float]:
        """True values of the parameters a ``model_error`` may change (names of
        :class:`wmrsim.dynamics.model_error.ModelError`): mass [kg], yaw_inertia about P [kg m^2],
        com_offset [m], wheel_radius [m], track [m], wheelbase [m] (steered robots), friction [N m s/rad]."""
        raise NotImplementedError(f"robot {self.name!r} does not describe its parameters for model error")

    def _wheel_geoms(self, model: mujoco.MjModel) -> list[int]:
        """Geoms whose radius is the wheel radius (the tyres that touch the floor)."""
        return []

    def _track_bodies(self, model: mujoco.MjModel) -> list[int]:
        """Bodies placed at +-b across the robot (wheels, knuckles): moved to change the track."""
        return []

    def _wheelbase_bodies(self, model: mujoco.MjModel) -> list[int]:
        """Bodies placed a wheelbase ahead of P (front axle): moved to change it; none without one."""
        return []

    def _robot_bodies(self, model: mujoco.MjModel) -> list[int]:
        return [b for b in range(model.nbody) if self._in_subtree(model, b)]

    def _yaw_inertia_about_p(self, model: mujoco.MjModel) -> tuple[float, float, float]:
        """(m [kg], centre of mass ahead of P [m], yaw inertia about P [kg m^2]) of the whole robot."""
        data = self._at_identity(model)
        origin = data.xpos[self.base_body_id]
        bodies = self._robot_bodies(model)
        m = float(sum(model.body_mass[b] for b in bodies))
        com = sum(model.body_mass[b] * data.xipos[b] for b in bodies) / m - origin
        inertia = 0.0
        for b in bodies:
            rot = data.ximat[b].reshape(3, 3)
            offset = data.xipos[b] - origin
            inertia += (rot @ np.diag(model.body_inertia[b]) @ rot.T)[2, 2] + model.body_mass[b] * (
                offset[0] ** 2 + offset[1] ** 2)
        return m, float(com[0]), float(inertia)

    def perturbed(self, model: mujoco.MjModel, error: ModelError) -> tuple[mujoco.MjModel, Robot]:
        """A copy of ``model`` with this robot's parameters changed as ``error`` says, and a new
        adapter bound to it (its ``params`` and closed form read from the copy).

        Applied in order: mass (every body of the robot scaled, centres and inertias kept), wheel
        radius (the tyres' sizes), track and wheelbase (the bodies of :meth:`_track_bodies` and
        :meth:`_wheelbase_bodies` moved), centre of mass (the chassis' centre moved along x_R, to
        the true offset unless ``com_offset`` is given; the chassis is the heaviest body), joint
        friction, and last the yaw inertia about P (the chassis' inertia tensor about its
        vertical axis changed so the total is the target: the true value unless ``yaw_inertia`` is
        given). Raises ValueError for a change this robot cannot take (no wheelbase, or an inertia
        that would turn negative). The copy is only evaluated (M, bias), never stepped.
        """
        from wmrsim.dynamics.model_error import resolve

        true = {**self.model_parameters(), **self.drive_parameters(model)}
        out = copy.deepcopy(model)
        bodies = self._robot_bodies(out)
        base = max(bodies, key=lambda b: out.body_mass[b])  # the chassis: the heaviest body
        m0, d0, inertia0 = self._yaw_inertia_about_p(out)
        if error.mass is not None:
            out.body_mass[bodies] *= resolve(error.mass, true["mass"]) / m0
        if error.wheel_radius is not None:
            factor = resolve(error.wheel_radius, true["wheel_radius"]) / true["wheel_radius"]
            for g in self._wheel_geoms(out):
                if out.geom_type[g] == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
                    out.geom_size[g, [0, 2]] *= factor
                else:
                    out.geom_size[g, 0] *= factor
        if error.track is not None:
            out.body_pos[self._track_bodies(out), 1] *= resolve(error.track, true["track"]) / true["track"]
        if error.wheelbase is not None:
            front = self._wheelbase_bodies(out)
            if not front or "wheelbase" not in true:
                raise ValueError(f"model_error.wheelbase: robot {self.name!r} has no wheelbase")
            out.body_pos[front, 0] *= resolve(error.wheelbase, true["wheelbase"]) / true["wheelbase"]
        m, d, _ = self._yaw_inertia_about_p(out)
        target_d = resolve(error.com_offset, true["com_offset"])
        if abs(target_d - d) > 1e-12:
            out.body_ipos[base, 0] += (target_d - d) * m / out.body_mass[base]
        if error.friction is not None:
            dofs = [j for j in range(out.nv) if self._in_subtree(out, out.dof_bodyid[j]) and
                    out.dof_bodyid[j] != self.base_body_id]
            out.dof_damping[dofs] = resolve(error.friction, true["friction"]) * (
                out.dof_damping[dofs] / true["friction"])
        joints, tendons = self._drive_transmissions(out)
        for name in ("armature", "coulomb_friction"):
            change = getattr(error, name)
            if change is not None:
                value = resolve(change, true[name])
                if name == "armature":
                    out.dof_armature[joints] = value
                elif tendons:
                    out.tendon_frictionloss[tendons] = value
                else:
                    out.dof_frictionloss[joints] = value
        target = resolve(error.yaw_inertia, true["yaw_inertia"])
        _, _, inertia = self._yaw_inertia_about_p(out)
        if abs(target - inertia) > 1e-12 * inertia0:
            self._add_yaw_inertia(out, base, target - inertia)
        clone = type(self)()
        clone.bind(out, base_body=self.prefix)
        return out, clone

    def _drive_transmissions(self, model: mujoco.MjModel) -> tuple[list[int], list[int]]:
        """(dofs, tendons) the wheel-torque actuators drive: the dofs of their joints (a tendon's joints
        included: they carry the drive train's armature) and their tendons (which carry its friction)."""
        joints, tendons = [], []
        for a, kind in zip(self.actuator_ids, self.input_kinds):
            if kind != WHEEL_TORQUE:
                continue
            target = int(model.actuator_trnid[a, 0])
            if model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_TENDON:
                tendons.append(target)
                adr = model.tendon_adr[target]
                joints += [int(model.jnt_dofadr[model.wrap_objid[w]]) for w in range(adr, adr + model.tendon_num[target])]
            else:
                joints.append(int(model.jnt_dofadr[target]))
        return joints, tendons

    def drive_parameters(self, model: mujoco.MjModel) -> dict[str, float]:
        """The armature [kg m^2] of the first joint a wheel-torque input drives (the wheel's own plus its
        share of the reflected rotor inertia) and that input's Coulomb friction [N m], for ``model_error``."""
        joints, tendons = self._drive_transmissions(model)
        friction = model.tendon_frictionloss[tendons[0]] if tendons else model.dof_frictionloss[joints[0]]
        return {"armature": float(model.dof_armature[joints[0]]), "coulomb_friction": float(friction)}

    def _add_yaw_inertia(self, model: mujoco.MjModel, body: int, delta: float) -> None:
        """Add ``delta`` [kg m^2] to ``body``'s inertia about its frame's vertical axis (and delta / 2 about
        the horizontal ones, as a planar ring of mass would), re-diagonalized."""
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, model.body_iquat[body])
        rot = rot.reshape(3, 3)
        tensor = rot @ np.diag(model.body_inertia[body]) @ rot.T
        # a planar ring of mass adds (delta/2, delta/2, delta): the tensor stays physical (triangle inequality)
        tensor += np.diag([0.5 * delta, 0.5 * delta, delta])
        values, vectors = np.linalg.eigh(tensor)
        if values.min() <= 0:
            raise ValueError(f"model_error: the yaw inertia asked for needs {delta:+.4g} kg m^2 on body "
                             f"{model.body(body).name!r}, which leaves no physical inertia tensor")
        if np.linalg.det(vectors) < 0:
            vectors[:, 0] *= -1
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, vectors.ravel())
        model.body_inertia[body] = values
        model.body_iquat[body] = quat

    @property
    @abstractmethod
    def capabilities(self) -> Capabilities:
        """Geometry and abilities of the bound robot (for ``ControllerContext``)."""

    def single_track(self, tyres: Any) -> Any:
        """The bound robot's dynamic single-track model with ``tyres`` (a resolved
        :class:`wmrsim.tyres.Tyres`; None: the robot's defaults), for ``ControllerContext``; None
        for robots that are not a car (``SINGLE_TRACK`` is in the car's abilities)."""
        return None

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

    # ----- the same maps as plain floats, for the runner's hot path ------------------------------
    # ``data`` holds the current state and ``q``, ``qd`` are its qpos and qvel as lists
    # (``tolist()`` after mj_step1). The defaults go through the array methods above; the bundled
    # robots override them with scalar code, since the closed loop calls them every physics step
    # (tests/test_fast_path.py checks that both agree).
    @property
    def map_dofs(self) -> tuple[int, ...]:
        """The dofs where S(q) or S_dot nu can be nonzero (every dof by default), ascending."""
        return tuple(range(self.nv))

    def sparse_maps(self, data: mujoco.MjData, q: list[float], theta: float, nu: tuple[float, float]
                    ) -> tuple[list[float], list[float], list[float]]:
        """(S[:, 0], S[:, 1], S_dot nu) on :attr:`map_dofs`; ``theta``: the heading [rad], ``nu`` measured."""
        pose = Pose(q[self.free_qpos], q[self.free_qpos + 1], theta)
        dofs = list(self.map_dofs)
        S = self.velocity_map(data, pose)[dofs]
        return S[:, 0].tolist(), S[:, 1].tolist(), self.velocity_map_rate(data, np.array(nu), pose)[dofs].tolist()

    def measured_nu(self, data: mujoco.MjData, qd: list[float], v: float, omega: float) -> tuple[float, float]:
        """The measured pseudo-velocities :meth:`pseudo_velocity` for the measured twist (v, omega)."""
        if self.nu_is_twist:
            return v, omega
        n0, n1 = self.pseudo_velocity(data, Twist(v, omega))
        return float(n0), float(n1)

    def nu_target(self, v: float, omega: float, dv: float, domega: float) -> tuple[float, float, float, float]:
        """(nu_c, dnu_c/dt) of :meth:`velocity_target` for the command (v, omega) and its rate, flat."""
        if self.nu_is_twist:
            return v, omega, dv, domega
        (t0, t1), (r0, r1) = self.velocity_target(Twist(v, omega), Twist(dv, domega))
        return float(t0), float(t1), float(r0), float(r1)

    def angle_target(self, data: mujoco.MjData, q: list[float]) -> tuple[int, float, float] | None:
        """(index into nu, target angle, measured angle) [rad] of :meth:`position_target`, or None."""
        if self.nu_is_twist:
            return None
        index, target = self.position_target()
        if not len(index):
            return None
        return int(index[0]), float(target[0]), float(self.positions(data)[0])

    def rates(self, qd: list[float]) -> list[float]:
        """:meth:`actuator_rates` of qvel ``qd``, as a list [rad/s]."""
        return self.actuator_rates(np.array(qd)).tolist()

    def rate_weights(self) -> list[list[tuple[int, float]]]:
        """Per input, its transmission rate as (index into :attr:`map_dofs`, weight) pairs: the rate of a
        joint velocity that is nonzero on the map dofs alone is sum(weight * qvel[map_dofs[index]])
        (:meth:`rates` of the unit vector on each; a tendon input's is the mean of its joints')."""
        out = []
        for a in range(len(self.input_kinds)):
            weights = []
            for k, dof in enumerate(self.map_dofs):
                probe = [0.0] * self.nv
                probe[dof] = 1.0
                w = self.rates(probe)[a]
                if w != 0.0:
                    weights.append((k, float(w)))
            out.append(weights)
        return out

    def sparse_coefficients(self) -> tuple[np.ndarray, tuple[tuple[int, ...], ...]] | None:
        """:meth:`sparse_maps` and :meth:`rates` as tables for the compiled kernel (``wmrsim.compiled``), or None.

        (K, rate_dofs): K (len(map_dofs), 10) with, per map dof, S[:, 0] = K0 + K1 c + K2 s,
        S[:, 1] = K3 + K4 c + K5 s and S_dot nu = K6 n0 n1 c + K7 n0 n1 s + K8 n1^2 c + K9 n1^2 s
        (c, s = cos, sin of the heading; nu = (n0, n1) measured); rate_dofs: per input, the dofs
        whose mean qvel is its rate [rad/s]. Only robots whose measured and target nu are the twist
        itself, with no angle target, provide it (the kernel checks it against sparse_maps).
        """
        return None

    def steering_coefficients(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[tuple[int, ...], ...]] | None:
        """A steered robot's command map, maps and servo as tables for the compiled kernel's
        steering branch (``wmrsim.compiled``; the car: :meth:`wmrsim.robots.carlike.CarLike.steering_coefficients`),
        or None. A robot gives this or :meth:`sparse_coefficients`, not both."""
        return None

    # ----- identification: the reduced dynamics linear in their parameters ----------------------
    #: names of the parameters theta the reduced dynamics are linear in (``regressor``); empty: none
    regressor_names_units: ClassVar[tuple[tuple[str, str], ...]] = ()

    @classmethod
    def regressor_names(cls) -> tuple[str, ...]:
        """Names of theta, in the order of the regressor's columns."""
        return tuple(name for name, _ in cls.regressor_names_units)

    def regressor(self, data: mujoco.MjData, nu: np.ndarray, nu_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(Y (n_pseudo, p), rest (n_pseudo,)) with Mbar nu_dot + Vbar nu + Fbar = Y theta + rest.

        theta are the parameters of ``regressor_names_units`` (identified by ``wmrsim identify``);
        ``rest`` holds the terms whose parameters are taken as known (zero where theta covers all).
        """
        raise NotImplementedError(f"robot {self.name!r} has no identification model")

    def regressor_truth(self) -> dict[str, float]:
        """The true theta of :meth:`regressor`, from the parameters read from the MJCF."""
        raise NotImplementedError(f"robot {self.name!r} has no identification model")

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
