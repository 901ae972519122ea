"""Computed-torque velocity tracking of the reduced (constrained) dynamics.

u = dv_c/dt + K_c (v_c - v)                       (the velocity-tracking input)
tau = Bbar^-1 (Mbar u + Vbar v + Fbar)            (computed torque)

with Mbar = S^T M S, Vbar v = S^T (M S_dot v + c(q, q_dot)), Fbar = -S^T qfrc_passive and
Bbar = S^T B: the reduced dynamics of the nonholonomic platform (Fierro & Lewis 1997, "Control of
a nonholonomic mobile robot: backstepping kinematics into dynamics"; Canudas de Wit, Siciliano &
Bastin (eds.), "Theory of Robot Control", 1996, part II). ``model: mjcf`` forms them from MuJoCo
(M from ``mj_fullM``, c from ``qfrc_bias``); ``model: analytic`` uses the closed form the robot
adapter provides (``Robot.reduced_model``) from the parameters it read from the compiled MJCF.
The algorithm is the same for every robot: it reads the pseudo-velocities nu, S(q), S_dot nu and B
from the adapter (nothing here names a robot).

``model_error`` (:mod:`wmrsim.dynamics.model_error`) makes the loop's model wrong while the plant
stays true: ``model: mjcf`` then evaluates M and the bias on a perturbed copy of the MjModel (with
the perturbed adapter's S), ``model: analytic`` the closed form with the perturbed parameters.
``model: identified`` uses the parameters a ``wmrsim identify`` experiment wrote
(:mod:`wmrsim.identify`): Mbar nu_dot + Vbar nu + Fbar = Y(q, nu, nu_dot) theta + rest, with the
adapter's regressor Y (``Robot.regressor``) and the identified theta.

The drive trains' Coulomb friction (``frictionloss`` on each wheel-torque input's joint or tendon,
``wmrsim.actuators``) is a constraint force MuJoCo's M and bias do not hold; with
``friction_compensation`` (on by default, as a motor controller that knows its gearbox would) each
such input adds f rate_c / sqrt(rate_c^2 + eps^2), f the friction its model has and rate_c the
transmission rate the target nu_c implies (a feed-forward: at the measured rate a wheel at rest
would see none and stick).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from pydantic import Field, model_validator

from wmrsim.actuators import coulomb_feedforward, transmission_friction
from wmrsim.dynamics.base import INNER_LOOPS, InnerLoop, InnerLoopParams
from wmrsim.dynamics.model_error import ModelError
from wmrsim.kinematics import Pose, Twist
from wmrsim.robots.base import WHEEL_TORQUE, Robot

if TYPE_CHECKING:
    from wmrsim.plants import MuJoCoPlant


class ModelSource(str, Enum):
    mjcf = "mjcf"
    analytic = "analytic"
    identified = "identified"


class ComputedTorqueParams(InnerLoopParams):
    k_v: float = Field(25.0, gt=0, description="velocity-error gain on v [1/s] (K_c[0, 0])")
    k_omega: float = Field(25.0, gt=0, description="velocity-error gain on omega [1/s] (K_c[1, 1]); on the "
                           "second pseudo-velocity (the steering rate of a car)")
    k_position: float = Field(10.0, gt=0, description="angle-error gain [1/s] for pseudo-velocities that are "
                              "the rate of an angle target (a steering angle): nu_c += k_position (angle_c - angle)")
    model: ModelSource = Field(ModelSource.mjcf, description="where Mbar, Vbar, Fbar come from: the MJCF, the "
                               "adapter's closed form, or an identified parameter file")
    model_error: ModelError | None = Field(None, description="parameters the model gets wrong (factors, or "
                                           "{value: x} in the parameter's unit); the plant stays true")
    friction_compensation: bool = Field(True, description="add the drive trains' Coulomb friction (the model's "
                                        "frictionloss on each wheel-torque transmission) at the target's rates")
    friction_smoothing: float = Field(0.1, gt=0, description="eps [rad/s]: the width of the friction "
                                      "feed-forward's smoothed sign, in transmission rate")
    parameters: str | None = Field(None, description="identified parameter file (YAML from `wmrsim identify`) "
                                   "for model: identified; a relative path is resolved against the scenario file")

    @model_validator(mode="after")
    def _consistent(self) -> "ComputedTorqueParams":
        if self.model is ModelSource.identified and self.parameters is None:
            raise ValueError("model: identified needs parameters: PATH (a file written by `wmrsim identify`)")
        if self.model is not ModelSource.identified and self.parameters is not None:
            raise ValueError("parameters: PATH is only used with model: identified")
        if self.model is ModelSource.identified and self.model_error is not None:
            raise ValueError("model_error perturbs the mjcf or analytic model; an identified model has its own error")
        return self

    def resolve_paths(self, base: Path) -> "ComputedTorqueParams":
        """Resolve ``parameters`` against the scenario's folder and check that the file reads."""
        if self.parameters is None:
            return self
        from wmrsim.identify import read_parameters  # lazily: identification needs the runner

        path = Path(self.parameters)
        if not path.is_absolute():
            path = base / path
        read_parameters(path)
        return self.model_copy(update={"parameters": str(path)})

    def robot_problem(self, robot: str) -> str | None:
        if self.model_error is not None and self.model_error.named:
            from wmrsim.robots import ROBOTS  # lazily: a world is compiled only for a model error
            from wmrsim.world import build_world

            world = build_world(ROBOTS.get(robot)(), Pose(0.0, 0.0, 0.0), timestep=0.001)
            try:
                world.robot.perturbed(world.model, self.model_error)
            except ValueError as exc:
                return str(exc)
        if self.parameters is None:
            return None
        from wmrsim.identify import read_parameters

        identified = read_parameters(Path(self.parameters)).robot
        if identified != robot:
            return f"parameters: {self.parameters} identifies robot {identified!r}, not this scenario's {robot!r}"
        return None


def reduced_dynamics_mjcf(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    robot: Robot,
    nu: Twist | np.ndarray,
    *,
    pose: Pose | None = None,
    M: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Mbar [2x2], Vbar nu + Fbar [2], Bbar [2xnu]) from MuJoCo at the current state.

    ``nu`` are the robot's pseudo-velocities ((v, omega) for the differential drive).

    Needs M and qfrc_bias for the state in ``data`` (after mj_step1 or mj_forward). ``pose`` is
    the robot's pose if already read; ``M`` an optional (nv, nv) buffer for the dense inertia.
    """
    S = robot.velocity_map(data, pose)
    if M is None:
        M = np.empty((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    Mbar = S.T @ M @ S
    bias = S.T @ (M @ robot.velocity_map_rate(data, nu, pose) + data.qfrc_bias - data.qfrc_passive)
    return Mbar, bias, S.T @ robot.input_map()


def input_gains(bgain, col0, col1) -> tuple[float, float, float, float]:
    """Bbar = S^T B as (b00, b01, b10, b11), from B per input on the map dofs (``bgain``: two rows) and
    S's columns there, input by input. Plain loops over sequences (lists on the Python path, arrays in
    the compiled kernel, which compiles this function)."""
    b00 = b10 = b01 = b11 = 0.0
    for k in range(len(col0)):
        if bgain[0][k] != 0.0:
            b00 += col0[k] * bgain[0][k]
            b10 += col1[k] * bgain[0][k]
    for k in range(len(col0)):
        if bgain[1][k] != 0.0:
            b01 += col0[k] * bgain[1][k]
            b11 += col1[k] * bgain[1][k]
    return b00, b01, b10, b11


def reduced_force(col0, col1, Ma, bias, passive, dofs) -> tuple[float, float]:
    """S^T (M a + c - passive) on the map dofs ``dofs``: the reduced generalized force [N, N m] from the
    product ``Ma`` (``mj_mulM``) and MuJoCo's bias and passive forces (full-length sequences)."""
    f0 = f1 = 0.0
    for k in range(len(dofs)):
        dof = dofs[k]
        g = Ma[dof] + bias[dof] - passive[dof]
        f0 += col0[k] * g
        f1 += col1[k] * g
    return f0, f1


def robust_parts(col0, col1, Mu, Mr, bias, passive, dofs) -> tuple[float, float, float, float]:
    """Mbar u = S^T (M S u) and Vbar nu + Fbar = S^T (M S_dot nu + c - passive) apart, from the two
    products ``Mu``, ``Mr``: what :func:`robust_force` sizes its term by."""
    i0 = i1 = h0 = h1 = 0.0
    for k in range(len(dofs)):
        dof = dofs[k]
        g = Mr[dof] + bias[dof] - passive[dof]
        i0 += col0[k] * Mu[dof]
        i1 += col1[k] * Mu[dof]
        h0 += col0[k] * g
        h1 += col1[k] * g
    return i0, i1, h0, h1


def cramer(f0: float, f1: float, b00: float, b01: float, b10: float, b11: float) -> tuple[float, float]:
    """Bbar^-1 (f0, f1) for the 2x2 Bbar = [[b00, b01], [b10, b11]] by Cramer's rule: the two inputs."""
    det = b00 * b11 - b01 * b10
    return (b11 * f0 - b01 * f1) / det, (b00 * f1 - b10 * f0) / det


def robust_force(robust: tuple[float, float, float, float, float, bool], i0: float, i1: float, h0: float,
                 h1: float, e0: float, e1: float) -> tuple[float, float]:
    """Mbar u + Vbar nu + Fbar + rho sat(e / phi) (or rho sgn(e)), rho = delta (|Mbar u| + |Vbar nu + Fbar|)
    + eta, per pseudo-velocity, in floats: ``RobustComputedTorque._force`` (Slotine & Li 1991, ch. 7) for
    Mbar u = (i0, i1), Vbar nu + Fbar = (h0, h1) and the velocity error (e0, e1)."""
    delta, eta0, eta1, phi0, phi1, sign = robust
    rho0 = delta * (abs(i0) + abs(h0)) + eta0
    rho1 = delta * (abs(i1) + abs(h1)) + eta1
    if sign:
        s0 = 1.0 if e0 > 0.0 else (-1.0 if e0 < 0.0 else 0.0)
        s1 = 1.0 if e1 > 0.0 else (-1.0 if e1 < 0.0 else 0.0)
    else:
        s0, s1 = min(max(e0 / phi0, -1.0), 1.0), min(max(e1 / phi1, -1.0), 1.0)
    return (i0 + h0) + rho0 * s0, (i1 + h1) + rho1 * s1


@dataclass
class _SparseModel:
    """What :meth:`ComputedTorque.step_inputs` resolves once per case: the dofs S touches, buffers
    for qacc and M qacc, views of MuJoCo's bias and passive forces, B per input on those dofs, the
    servo input's index (-1: none)."""

    dofs: tuple[int, ...]
    dof_index: np.ndarray
    acc: np.ndarray
    Ma: np.ndarray
    bias: np.ndarray
    passive: np.ndarray
    B: list[list[tuple[int, float]]]
    #: B per input on the map dofs, dense (two rows): :func:`input_gains`
    bgain: list[list[float]]
    servo: int
    k_v: float
    k_omega: float
    k_position: float
    #: the robot's pseudo-velocities are (v, omega) themselves (``Robot.nu_is_twist``)
    twist: bool
    #: Bbar where it is constant (``Robot.constant_input_gains``), else None (formed each step)
    Bbar: tuple[float, float, float, float] | None
    #: per input: (Coulomb friction [N m], its transmission rate as (map-dof index, weight) pairs)
    feedforward: list[tuple[float, list[tuple[int, float]]]]
    eps2: float
    #: the loop's own model: the plant's MjModel, MjData and adapter, or a model error's perturbed copies
    #: (``perturbed``: the plant's state is copied into them and their forward dynamics run each update)
    model: mujoco.MjModel = None
    data: mujoco.MjData = None
    robot: Robot = None
    perturbed: bool = False
    #: the robust term's constants (delta, eta_0, eta_1, phi_0, phi_1, sign), or None (``_robust``)
    robust: tuple[float, float, float, float, float, bool] | None = None


@INNER_LOOPS.register("computed_torque")
class ComputedTorque(InnerLoop):
    """Model-based velocity tracking: computed torque on the reduced dynamics (Fierro & Lewis 1997)."""

    Params = ComputedTorqueParams
    description = "computed torque: tau = Bbar^-1 (Mbar u + Vbar v + Fbar) (Fierro & Lewis 1997)"

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot, *,
              input_limits: np.ndarray | None = None) -> None:
        super().reset(model, data, robot, input_limits=input_limits)
        n_pseudo = robot.velocity_map(data).shape[1]
        if n_pseudo != model.nu:
            raise ValueError(f"computed torque needs one input per pseudo-velocity; robot {robot.name!r} has "
                             f"{model.nu} inputs for {n_pseudo} pseudo-velocities")
        if self.params.model is ModelSource.analytic and robot.reduced_model(data, np.zeros(n_pseudo)) is None:
            raise ValueError(f"inner_loop.model: analytic has no closed form for robot {robot.name!r}")
        self._gains = np.array([self.params.k_v, self.params.k_omega])
        self._M = np.empty((model.nv, model.nv))
        # the loop's own model: the plant's (no error), or a perturbed copy (model_error)
        self._model_model, self._model_data, self._model_robot = model, data, robot
        self._perturbed = self.params.model_error is not None and bool(self.params.model_error.named)
        if self._perturbed:
            self._model_model, self._model_robot = robot.perturbed(model, self.params.model_error)
            self._model_model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT
                                                      | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
            self._model_data = mujoco.MjData(self._model_model)
        self._coulomb = self._transmission_friction(self._model_model, robot)
        self._theta = None
        if self.params.model is ModelSource.identified:
            from wmrsim.identify import read_parameters

            identified = read_parameters(Path(self.params.parameters))
            if identified.robot != robot.name:
                raise ValueError(f"inner_loop.parameters: {self.params.parameters} identifies robot "
                                 f"{identified.robot!r}, not {robot.name!r}")
            names = robot.regressor_names()
            self._theta = np.array([identified.parameters[n] for n in names])
            if "coulomb_friction" in names:  # the identified friction, fed forward at the target's rates
                k = names.index("coulomb_friction")
                wheels = np.array([kind == WHEEL_TORQUE for kind in robot.input_kinds])
                on = self.params.friction_compensation
                self._coulomb = np.where(wheels, self._theta[k], 0.0) if on else np.zeros(model.nu)
                if on:
                    self._theta[k] = 0.0
        self._reset_sparse(model, data, robot)

    def _transmission_friction(self, model: mujoco.MjModel, robot: Robot) -> np.ndarray:
        """(nu,) the Coulomb friction [N m] the loop compensates on each wheel-torque input (zeros when off)."""
        wheels = np.array([kind == WHEEL_TORQUE for kind in robot.input_kinds])
        if not self.params.friction_compensation or not len(wheels):
            return np.zeros(model.nu)
        return np.where(wheels, transmission_friction(model, robot.actuator_ids), 0.0)

    def _feedforward(self, rates: np.ndarray) -> np.ndarray:
        """The inputs that cancel the model's Coulomb friction at transmission rates ``rates`` [rad/s]."""
        eps2 = self.params.friction_smoothing ** 2
        return np.array([coulomb_feedforward(float(f), float(r), eps2) if f > 0.0 else 0.0
                         for f, r in zip(self._coulomb, rates)])

    def _robust(self) -> tuple[float, float, float, float, float, bool] | None:
        """The robust term's constants for the sparse path (``RobustComputedTorque``); None: no robust term."""
        return None

    def _reset_sparse(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot) -> None:
        """Set up :meth:`step_inputs`: the MJCF model (the plant's, or a model error's perturbed copy)
        in plain floats, or None (the array path: analytic and identified models, plugin forces)."""
        self._sparse = None
        plain_force = type(self)._force is ComputedTorque._force
        if self.params.model is not ModelSource.mjcf or model.nu != 2 or (
                not plain_force and type(self)._robust is ComputedTorque._robust):
            return
        own_model, own_data, own_robot = self._model_model, self._model_data, self._model_robot
        dofs = robot.map_dofs
        if own_robot.map_dofs != dofs:
            return
        B = own_robot.input_map()
        servo, _ = robot.servo_inputs()
        self._sparse = _SparseModel(
            dofs=dofs, dof_index=np.array(dofs, dtype=int), acc=np.zeros(model.nv), Ma=np.zeros(model.nv),
            bias=own_data.qfrc_bias, passive=own_data.qfrc_passive,
            B=[[(k, float(B[dof, a])) for k, dof in enumerate(dofs) if B[dof, a] != 0.0] for a in range(model.nu)],
            bgain=[[float(B[dof, a]) for dof in dofs] for a in range(model.nu)],
            servo=int(servo[0]) if len(servo) else -1, k_v=self.params.k_v, k_omega=self.params.k_omega,
            k_position=self.params.k_position, twist=robot.nu_is_twist, Bbar=None,
            feedforward=self._rate_weights(own_robot), eps2=self.params.friction_smoothing ** 2,
            model=own_model, data=own_data, robot=own_robot, perturbed=self._perturbed, robust=self._robust())
        if own_robot.constant_input_gains:
            col0, col1, _ = own_robot.sparse_maps(own_data, data.qpos.tolist(), 0.0, (0.0, 0.0))
            self._sparse.Bbar = input_gains(self._sparse.bgain, col0, col1)

    def _rate_weights(self, robot: Robot) -> list[tuple[float, list[tuple[int, float]]]]:
        """Per input: its friction and its transmission rate as weights on the map dofs
        (``Robot.rate_weights``; none where it has no friction), for the sparse path and the kernel."""
        return [(float(f), weights if f > 0.0 else []) for f, weights in zip(self._coulomb, robot.rate_weights())]

    def _model_state(self) -> mujoco.MjData:
        """The perturbed model's MjData at the plant's state (positions and velocities copied)."""
        d = self._model_data
        d.qpos[:] = self.data.qpos
        d.qvel[:] = self.data.qvel
        mujoco.mj_fwdPosition(self._model_model, d)
        mujoco.mj_fwdVelocity(self._model_model, d)
        return d

    def _dynamics(self, nu: np.ndarray, u: np.ndarray, pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Mbar u, Vbar nu + Fbar, Bbar) of the loop's model at the current state."""
        if self._theta is not None:
            robot = self.robot
            Y, rest = robot.regressor(self.data, nu, u)
            Y0, rest0 = robot.regressor(self.data, nu, np.zeros_like(u))
            bias = Y0 @ self._theta + rest0
            Bbar = robot.velocity_map(self.data, pose).T @ robot.input_map()
            return Y @ self._theta + rest - bias, bias, Bbar
        if self.params.model is ModelSource.analytic:
            Mbar, bias, Bbar = self._model_robot.reduced_model(self.data, nu)
        elif self._perturbed:
            Mbar, bias, Bbar = reduced_dynamics_mjcf(self._model_model, self._model_state(), self._model_robot, nu,
                                                     pose=pose, M=self._M)
        else:
            Mbar, bias, Bbar = reduced_dynamics_mjcf(self.model, self.data, self.robot, nu, pose=pose, M=self._M)
        return Mbar @ u, bias, Bbar

    def step_inputs(self, v_c: float, omega_c: float, dv_c: float, domega_c: float, plant: "MuJoCoPlant") -> list[float]:
        """:meth:`inputs` in plain floats, for the runner's hot path (``model: mjcf``, two inputs).

        The generalized force is formed as S^T (M (S u + S_dot nu) + c - passive), the same
        Mbar u + Vbar nu + Fbar with one sparse M-vector product (``mj_mulM``) in place of the
        dense S^T M S: S is nonzero only on the robot's ``map_dofs``. Other models take the array path.
        """
        if self._sparse is None:
            return super().step_inputs(v_c, omega_c, dv_c, domega_c, plant)
        force, Bbar, target = self._sparse_terms(v_c, omega_c, dv_c, domega_c, plant)
        return self._add_feedforward(self._solve(force, Bbar), target)

    def _add_feedforward(self, inputs: list[float], target: tuple[float, float]) -> list[float]:
        """``inputs`` plus the friction feed-forward at the target nu_c (the sparse path's floats)."""
        t0, t1 = target
        col0, col1 = self._last_cols
        for a, (friction, weights) in enumerate(self._sparse.feedforward):
            if friction > 0.0:
                rate = 0.0
                for k, w in weights:
                    rate += w * (col0[k] * t0 + col1[k] * t1)
                inputs[a] += coulomb_feedforward(friction, rate, self._sparse.eps2)
        return inputs

    def _sparse_terms(self, v_c: float, omega_c: float, dv_c: float, domega_c: float, plant: "MuJoCoPlant"
                      ) -> tuple[tuple[float, float], tuple[float, float, float, float], tuple[float, float]]:
        """(Mbar u + Vbar nu + Fbar [+ the robust term], Bbar as (b00, b01, b10, b11), nu_c) at the current
        state, in floats. The targets and the measured nu are the plant's (its adapter's); M, the bias, S,
        S_dot nu and B are the loop's own model's (a model error's perturbed copy at the plant's state),
        and so is the S that maps nu_c to the friction feed-forward's rates (:meth:`_add_feedforward`)."""
        sparse, robot, data, q = self._sparse, self.robot, self.data, plant.q
        if sparse.twist:  # nu = (v, omega): the command is the target, no angle target
            t0, t1, r0, r1, n0, n1 = v_c, omega_c, dv_c, domega_c, plant.v, plant.omega
        else:
            t0, t1, r0, r1 = robot.nu_target(v_c, omega_c, dv_c, domega_c)
            n0, n1 = robot.measured_nu(data, plant.qd, plant.v, plant.omega)
            angle = robot.angle_target(data, q)
            if angle is not None:  # an angle target: track its rate plus k_position times its error
                index, target, measured = angle
                if index:
                    t1 += sparse.k_position * (target - measured)
                else:
                    t0 += sparse.k_position * (target - measured)
        u0 = r0 + sparse.k_v * (t0 - n0)
        u1 = r1 + sparse.k_omega * (t1 - n1)
        own = sparse.data
        if sparse.perturbed:  # the model's M and bias at the plant's state
            own.qpos[:], own.qvel[:] = data.qpos, data.qvel
            mujoco.mj_fwdPosition(sparse.model, own)
            mujoco.mj_fwdVelocity(sparse.model, own)
        col0, col1, rate = sparse.robot.sparse_maps(own, q, plant.theta, (n0, n1))
        self._last_cols = (col0, col1)
        acc, Ma, index = sparse.acc, sparse.Ma, sparse.dof_index
        bias, passive = sparse.bias.tolist(), sparse.passive.tolist()
        if sparse.robust is None:
            acc.put(index, [a * u0 + b * u1 + c for a, b, c in zip(col0, col1, rate)])
            mujoco.mj_mulM(sparse.model, own, Ma, acc)
            f0, f1 = reduced_force(col0, col1, Ma.tolist(), bias, passive, sparse.dofs)
        else:  # RobustComputedTorque._force: Mbar u and Vbar nu + Fbar apart, then the robust term
            acc.put(index, [a * u0 + b * u1 for a, b in zip(col0, col1)])
            mujoco.mj_mulM(sparse.model, own, Ma, acc)
            Mu = Ma.tolist()
            acc.put(index, rate)
            mujoco.mj_mulM(sparse.model, own, Ma, acc)
            i0, i1, h0, h1 = robust_parts(col0, col1, Mu, Ma.tolist(), bias, passive, sparse.dofs)
            f0, f1 = robust_force(sparse.robust, i0, i1, h0, h1, t0 - n0, t1 - n1)
        return (f0, f1), sparse.Bbar or input_gains(sparse.bgain, col0, col1), (t0, t1)

    def _solve(self, force: tuple[float, float], Bbar: tuple[float, float, float, float]) -> list[float]:
        """The inputs for the generalized force: Bbar^-1 force (Cramer's rule), or beside a servo
        (which gets its set point) the torque input from its own row."""
        (f0, f1), (b00, b01, b10, b11) = force, Bbar
        servo = self._sparse.servo
        if servo >= 0:
            set_point = float(self.robot.servo_inputs()[1][0])
            return [set_point, f1 / b11] if servo == 0 else [f0 / b00, set_point]
        return list(cramer(f0, f1, b00, b01, b10, b11))

    def _force(self, inertial: np.ndarray, bias: np.ndarray, error: np.ndarray) -> np.ndarray:
        """The generalized force the loop asks for: Mbar u + Vbar nu + Fbar (the robust loop adds gamma)."""
        return inertial + bias

    def inputs(self, command: Twist, command_rate: Twist, measured: Twist, pose: Pose) -> np.ndarray:
        robot = self.robot
        target, target_rate = robot.velocity_target(command, command_rate)
        nu = robot.pseudo_velocity(self.data, measured)
        angle_index, angle_target = robot.position_target()
        if angle_index.size:  # an angle target: track its rate plus k_position times its error
            target = target.copy()
            target[angle_index] += self.params.k_position * (angle_target - robot.positions(self.data))
        error = target - nu
        u = target_rate + self._gains * error
        inertial, bias, Bbar = self._dynamics(nu, u, pose)
        force = self._force(inertial, bias, error)
        servo, set_points = robot.servo_inputs()
        if servo.size:  # position servos act on their own; solve for the torque inputs only
            out = self._torques_beside_servos(force, Bbar, servo, set_points)
        else:
            (a, b), (c, d) = Bbar  # square (checked in reset); Cramer's rule costs less than numpy's solve
            det = a * d - b * c
            out = np.array([d * force[0] - b * force[1], a * force[1] - c * force[0]]) / det
        if self._coulomb.any():
            out = out + self._feedforward(robot.actuator_rates(robot.velocity_map(self.data, pose) @ target))
        return out

    @staticmethod
    def _torques_beside_servos(force: np.ndarray, Bbar: np.ndarray, servo: np.ndarray,
                               set_points: np.ndarray) -> np.ndarray:
        """Inputs when some are servo set points: the torque inputs solve the rows of their own
        pseudo-velocities (the adapter orders inputs like its pseudo-velocities), the servos get
        their set points. The servo's own torque enters those rows only through Bbar, which the
        adapter's S keeps zero for a steering servo (it drives phi_dot alone)."""
        torque = np.setdiff1d(np.arange(Bbar.shape[1]), servo)
        out = np.empty(Bbar.shape[1])
        out[servo] = set_points
        out[torque] = np.linalg.solve(Bbar[np.ix_(torque, torque)], force[torque])
        return out
