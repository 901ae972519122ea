"""The two plants behind one small interface, so that ``runner.simulate`` reads the same for both.

Each physics step the runner calls ``sense`` (measure the state, or say why it diverged), then
``actuate`` with the shaped command (inputs, clipping, joint rates), records, then ``advance``.
This runs every physics step, so both work in plain floats and lists, not small numpy arrays.

- :class:`MuJoCoPlant`: ``mj_step1`` (positions, velocities, M, bias of the current state), the
  robot's readout, the inner loop's inputs clipped to their limits, ``mj_step2``.
- :class:`KinematicPlant`: perfect velocity tracking, the robot moves at the (mapped) command over
  [t, t + dt] and its pose is integrated exactly (the unicycle; the kinematic car at its steering
  angle); ``data.qpos`` is kept meaningful (wheels, steering) for replay.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import mujoco
import numpy as np

from wmrsim.actuators import MotorModel
from wmrsim.disturbances import FrictionPatches, Pushes
from wmrsim.dynamics.base import InnerLoop
from wmrsim.kinematics import Pose, Twist
from wmrsim.limits import CommandLimits
from wmrsim.robots.base import Robot
from wmrsim.tyres import TyreLayer

#: a case diverges when |v| or |omega| exceed this multiple of their command limits
RUNAWAY_FACTOR = 5.0
#: MuJoCo warnings that mean it reset an unstable simulation
_BAD_STATE_WARNINGS = [
    ("bad qacc", mujoco.mjtWarning.mjWARN_BADQACC),
    ("bad qvel", mujoco.mjtWarning.mjWARN_BADQVEL),
    ("bad qpos", mujoco.mjtWarning.mjWARN_BADQPOS),
]


def unstable_state(data: mujoco.MjData) -> str:
    """The divergence reason after MuJoCo reset an unstable state, naming the check that fired.

    Which check fires first depends on the MuJoCo release: a NaN generalized force is a bad qacc in
    ``mj_step2`` on 4.0, and a bad qpos in the next ``mj_step1`` on 4.1."""
    bad = ", ".join(name for name, w in _BAD_STATE_WARNINGS if data.warning[w].number > 0)
    return f"MuJoCo found an unstable state ({bad or 'unknown'}) and reset it"


def free_body_readout(q, qd, a: int, d: int) -> tuple[float, float, float, float, float, float]:
    """P's pose and velocities from the base's free joint (qpos address ``a``, dof address ``d``): x, y [m],
    the heading theta [rad] of its quaternion (``Robot.pose``), v, omega (``Robot.body_velocity``) and the
    sideways velocity [m/s]. ``q``, ``qd``: qpos and qvel as lists (the Python path) or arrays (the
    compiled kernel, which compiles this function)."""
    w, x, y, z = q[a + 3], q[a + 4], q[a + 5], q[a + 6]
    theta = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    c, s = math.cos(theta), math.sin(theta)
    vx, vy = qd[d], qd[d + 1]
    return q[a], q[a + 1], theta, c * vx + s * vy, qd[d + 5], -s * vx + c * vy


class PlantDiverged(Exception):
    """The plant's state is unusable (``reason``); ``steps_done`` steps were recorded."""

    def __init__(self, reason: str, *, advanced: bool = False) -> None:
        super().__init__(reason)
        self.reason, self.advanced = reason, advanced


class SimPlant(ABC):
    """A plant the runner steps. After :meth:`sense` it holds the measured state of P as floats:
    ``x``, ``y`` [m], ``theta`` [rad], ``v`` [m/s], ``omega`` [rad/s] and the sideways velocity
    ``lateral`` [m/s] (``pose`` and ``twist`` give them as a Pose and a Twist)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot, start: Pose) -> None:
        self.model, self.data, self.robot = model, data, robot
        self.x, self.y, self.theta = start
        self.v = self.omega = self.lateral = 0.0

    @property
    def pose(self) -> Pose:
        return Pose(self.x, self.y, self.theta)

    @property
    def twist(self) -> Twist:
        return Twist(self.v, self.omega)

    @abstractmethod
    def sense(self) -> str | None:
        """Measure the state at the start of the step; the reason it diverged, or None."""

    @abstractmethod
    def actuate(self, v_c: float, omega_c: float, dv_c: float, domega_c: float,
                command_limited: bool) -> tuple[list[float], bool, list[float]]:
        """Apply the command v_c = (v_c, omega_c) with rate (dv_c, domega_c); returns the torques [N m]
        per actuator (recorded and scored), whether any input or the command was limited, and the
        actuated joints' rates [rad/s]. Raises :class:`PlantDiverged`."""

    @abstractmethod
    def hold(self) -> tuple[list[float], bool, list[float]]:
        """A physics step between inner-loop updates: the last :meth:`actuate`'s inputs held (zero-order
        hold); returns what :meth:`actuate` returns, for the state now."""

    @abstractmethod
    def advance(self, dt: float) -> None:
        """Move to the next step; raises :class:`PlantDiverged` when the simulator reset itself."""


class MuJoCoPlant(SimPlant):
    """Rigid-body dynamics: the inner loop's inputs drive MuJoCo.

    Names and views are resolved once; each step reads qpos and qvel once (``q``, ``qd``: lists
    the inner loop reads too) and works in plain floats, since this runs every physics step.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot, start: Pose, *,
                 inner: InnerLoop, input_limits: np.ndarray, limits: CommandLimits,
                 motor: MotorModel | None = None, friction: FrictionPatches | None = None,
                 pushes: Pushes | None = None, tyres: TyreLayer | None = None) -> None:
        super().__init__(model, data, robot, start)
        self.inner, self.limits = inner, limits
        self.low, self.high = input_limits[:, 0].tolist(), input_limits[:, 1].tolist()
        #: optional realism (docs/robustness.md): motor dynamics, floor friction per region, pushes
        self.motor, self.friction, self.pushes = motor, friction, pushes
        #: the tyres' slip forces (wmrsim.tyres; None: MuJoCo's contact friction)
        self.tyres = tyres
        self._qpos, self._qvel, self._ctrl = data.qpos, data.qvel, data.ctrl
        self._base_xmat = data.xmat[robot.base_body_id]
        self._free_qpos, self._free_dof = robot.free_qpos, robot.free_dof
        self._runaway = (RUNAWAY_FACTOR * limits.v_max, RUNAWAY_FACTOR * limits.omega_max)
        #: robots whose recorded torque is not the input itself (a position servo's)
        self._mapped_torques = type(robot).input_torques is not Robot.input_torques
        self.q: list[float] = []
        self.qd: list[float] = []
        #: the last update's clipped inputs (before the motor model) and saturation, held in between
        self._held: tuple[list[float], bool] = ([0.0] * model.nu, False)
        #: RK4 is not split in mj_step1 / mj_step2 (mj_step2 integrates with Euler): step whole
        self._whole_step = model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4

    def sense(self) -> str | None:
        if self.friction is not None:  # the wheels' friction where they stand, before the contacts
            self.friction.update_from(self.data)
        data = self.data
        t = data.time
        mujoco.mj_step1(self.model, data)
        if data.time < t:  # MuJoCo checks qpos and qvel in step1 too (4.1 finds a NaN force there)
            return unstable_state(data)
        q = self.q = self._qpos.tolist()
        qd = self.qd = self._qvel.tolist()
        self.x, self.y, theta, v, omega, self.lateral = free_body_readout(q, qd, self._free_qpos, self._free_dof)
        self.theta, self.v, self.omega = theta, v, omega
        if not math.isfinite(v + omega + self.x + self.y + theta):
            return "state is not finite (NaN or inf)"
        if not self._base_xmat[8] >= 0.5:  # Robot.is_upright
            return "robot tipped over (base tilted more than 60 degrees)"
        v_max, omega_max = self._runaway
        if abs(v) > v_max or abs(omega) > omega_max:
            return (f"runaway state (v={v:.3g} m/s, omega={omega:.3g} rad/s beyond "
                    f"{RUNAWAY_FACTOR:g}x the limits)")
        return None

    def actuate(self, v_c: float, omega_c: float, dv_c: float, domega_c: float,
                command_limited: bool) -> tuple[list[float], bool, list[float]]:
        raw = self.inner.step_inputs(v_c, omega_c, dv_c, domega_c, self)
        if not math.isfinite(sum(raw)):
            raise PlantDiverged(f"inner loop returned non-finite inputs {list(raw)}")
        tau = [min(max(u, lo), hi) for u, lo, hi in zip(raw, self.low, self.high)]
        saturated = command_limited or tau != raw
        self._held = (tau, saturated)
        return self._deliver(tau, saturated)

    def hold(self) -> tuple[list[float], bool, list[float]]:
        return self._deliver(*self._held)

    def _deliver(self, tau: list[float], saturated: bool) -> tuple[list[float], bool, list[float]]:
        """Write the inputs ``tau`` to ctrl (through the motor model); the recorded torques, saturation, rates."""
        rates = self.robot.rates(self.qd)
        ctrl = self._ctrl
        if self.motor is not None:
            if self.motor.lagged:
                delivered, clipped = self.motor.apply(np.array(tau), np.array(rates))
                tau = delivered.tolist()
            else:
                tau, clipped = self.motor.apply_floats(tau, rates)
            saturated = saturated or clipped
        if len(tau) == 2:  # two scalar writes cost less than one slice assignment
            ctrl[0], ctrl[1] = tau
        else:
            ctrl[:] = tau
        if self._mapped_torques:
            return self.robot.input_torques(self.data, np.array(tau)).tolist(), saturated, rates
        return tau, saturated, rates

    def advance(self, dt: float) -> None:
        data = self.data
        t = data.time
        if self.pushes is not None:
            self.pushes.apply(data, t)
        if self.tyres is not None:  # the slip forces of the state now, held over the step
            self.tyres.step(dt)
        if self._whole_step:  # RK4 over the step with ctrl held (its first stage redoes step1's work)
            mujoco.mj_step(self.model, data)
        else:
            mujoco.mj_step2(self.model, data)
        if data.time < t:  # MuJoCo resets the state (time included) when it goes unstable
            raise PlantDiverged(unstable_state(data), advanced=True)
        if self.tyres is not None:  # the loads the step's floor contacts carried, for the next step
            self.tyres.read_loads()


class KinematicPlant(SimPlant):
    """Perfect velocity tracking: q' = S(q) nu_c, integrated exactly; no actuator inputs.

    ``pose_only``: keep only the pose of P (the kinematic twin of a MuJoCo run, which scores its
    path alone): ``data.qpos`` and the joint rates are then not kept (zeros). A world with free
    bodies (a ball) always steps them.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot, start: Pose, *,
                 pose_only: bool = False) -> None:
        super().__init__(model, data, robot, start)
        self._pose, self._twist = start, Twist(0.0, 0.0)
        self.pose_only = pose_only
        self._zeros = [0.0] * model.nu
        self._maps_twist = type(robot).kinematic_twist is not Robot.kinematic_twist
        self._command = (0.0, 0.0, False)

    def sense(self) -> str | None:
        return None

    def actuate(self, v_c: float, omega_c: float, dv_c: float, domega_c: float,
                command_limited: bool) -> tuple[list[float], bool, list[float]]:
        robot = self.robot
        command = Twist(v_c, omega_c)
        self._command = (v_c, omega_c, command_limited)
        # the robot moves at the mapped v_c over [t, t + dt]
        twist = self._twist = robot.kinematic_twist(command) if self._maps_twist else command
        self.v, self.omega = twist
        if self.pose_only and not len(self.world_v):
            return self._zeros, command_limited, self._zeros
        qvel = robot.velocity_map(self.data, self._pose) @ robot.kinematic_pseudo_velocity(command)
        return self._zeros, command_limited, robot.actuator_rates(qvel).tolist()

    def hold(self) -> tuple[list[float], bool, list[float]]:
        v_c, omega_c, limited = self._command
        return self.actuate(v_c, omega_c, 0.0, 0.0, limited)

    #: qpos and qvel indices of the task's free bodies (a ball), which stay physical: set by the runner
    world_q: np.ndarray = np.zeros(0, dtype=int)
    world_v: np.ndarray = np.zeros(0, dtype=int)

    def advance(self, dt: float) -> None:
        pose = self._pose = self.robot.integrate(self._pose, self._twist, dt)
        self.x, self.y, self.theta = pose
        if len(self.world_v):  # step the physics for the free bodies, then put the robot back
            robot_q = self.data.qpos.copy()
            mujoco.mj_step(self.model, self.data)
            moved_q, moved_v = self.data.qpos[self.world_q], self.data.qvel[self.world_v]
            self.data.qpos[:] = robot_q
            self.robot.set_kinematic_state(self.data, pose, self._twist, dt)
            self.data.qpos[self.world_q], self.data.qvel[self.world_v] = moved_q, moved_v
        elif not self.pose_only:
            self.robot.set_kinematic_state(self.data, pose, self._twist, dt)
