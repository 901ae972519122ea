"""Computed-torque velocity tracking of the reduced (constrained) dynamics.

u = dv_c/dt + K_c (v_c - v)                       (the velocity-tracking input)
tau = Bbar^-1 (Mbar u + Vbar v + Fbar)            (computed torque)

with Mbar = S^T M S, Vbar v = S^T (M S_dot v + c(q, q_dot)), Fbar = -S^T qfrc_passive and
Bbar = S^T B: the reduced dynamics of the nonholonomic platform (Fierro & Lewis 1997, "Control of
a nonholonomic mobile robot: backstepping kinematics into dynamics"; Canudas de Wit, Siciliano &
Bastin (eds.), "Theory of Robot Control", 1996, part II). ``model: mjcf`` forms them from MuJoCo (M from ``mj_fullM``,
c from ``qfrc_bias``); ``model: analytic`` uses the closed form below with the parameters the robot
adapter read from the compiled MJCF.
"""

from __future__ import annotations

from enum import Enum

import mujoco
import numpy as np
from pydantic import Field

from wmrsim.dynamics.base import INNER_LOOPS, InnerLoop, InnerLoopParams
from wmrsim.kinematics import Pose, Twist
from wmrsim.robots.base import Robot
from wmrsim.robots.diffdrive import DiffDrive, DiffDriveParams


class ModelSource(str, Enum):
    mjcf = "mjcf"
    analytic = "analytic"


class ComputedTorqueParams(InnerLoopParams):
    k_v: float = Field(25.0, gt=0, description="velocity-error gain on v [1/s] (K_c[0, 0])")
    k_omega: float = Field(25.0, gt=0, description="velocity-error gain on omega [1/s] (K_c[1, 1])")
    model: ModelSource = Field(ModelSource.mjcf, description="where Mbar, Vbar, Fbar come from")


def reduced_dynamics_mjcf(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    robot: Robot,
    twist: Twist,
    *,
    pose: Pose | None = None,
    M: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Mbar [2x2], Vbar v + Fbar [2], Bbar [2xnu]) from MuJoCo at the current state.

    Needs M and qfrc_bias for the state in ``data`` (after mj_step1 or mj_forward). ``pose`` is
    the robot's pose if already read; ``M`` an optional (nv, nv) buffer for the dense inertia.
    """
    S = robot.velocity_map(data, pose)
    if M is None:
        M = np.empty((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    Mbar = S.T @ M @ S
    bias = S.T @ (M @ robot.velocity_map_rate(data, twist, pose) + data.qfrc_bias - data.qfrc_passive)
    return Mbar, bias, S.T @ robot.input_map()


def reduced_dynamics_analytic(p: DiffDriveParams, twist: Twist) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed-form (Mbar, Vbar v + Fbar, Bbar) of a differential drive about P.

    The Lagrangian model of Fierro & Lewis 1997 with the reference point moved to P (S(q) with
    d = 0, chassis centre of mass d_c ahead of P) and the wheel terms of the wheel-coordinate model
    (I_w on the axles, I_m, m_w; Indiveri 2002, RoboCamp notes; Canudas de Wit et al. 1996):
      Mbar = diag(m + 2 I_w / r^2,  I + 2 I_w b^2 / r^2)
      Vbar v = (-m_c d_c omega^2,  m_c d_c v omega)          (centripetal / Coriolis of the chassis)
      Fbar = (2 c v / r^2,  2 c b^2 omega / r^2)              (viscous wheel friction c)
      Bbar = (1/r) [[1, 1], [-b, b]] for tau = (tau_left, tau_right).
    """
    v, omega = twist
    r, b = p.r, p.b
    Mbar = np.diag([p.m + 2.0 * p.I_w / r**2, p.I + 2.0 * p.I_w * b**2 / r**2])
    coriolis = p.m_c * p.d_c * np.array([-(omega**2), v * omega])
    friction = 2.0 * p.wheel_damping / r**2 * np.array([v, b**2 * omega])
    Bbar = np.array([[1.0, 1.0], [-b, b]]) / r
    return Mbar, coriolis + friction, Bbar


@INNER_LOOPS.register("computed_torque")
class ComputedTorque(InnerLoop):
    """Model-based velocity tracking: computed torque on the reduced dynamics (Fierro & Lewis 1997)."""

    Params = ComputedTorqueParams
    description = "computed torque: tau = Bbar^-1 (Mbar u + Vbar v + Fbar) (Fierro & Lewis 1997)"

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot, *,
              input_limits: np.ndarray | None = None) -> None:
        super().reset(model, data, robot, input_limits=input_limits)
        if self.params.model is ModelSource.analytic and not isinstance(robot, DiffDrive):
            raise ValueError(f"inner_loop.model: analytic has no closed form for robot {robot.name!r}")
        self._gains = np.array([self.params.k_v, self.params.k_omega])
        self._M = np.empty((model.nv, model.nv))

    def inputs(self, command: Twist, command_rate: Twist, measured: Twist, pose: Pose) -> np.ndarray:
        u = np.asarray(command_rate) + self._gains * (np.asarray(command) - np.asarray(measured))
        if self.params.model is ModelSource.analytic:
            Mbar, bias, Bbar = reduced_dynamics_analytic(self.robot.params, measured)
        else:
            Mbar, bias, Bbar = reduced_dynamics_mjcf(self.model, self.data, self.robot, measured, pose=pose, M=self._M)
        force = Mbar @ u + bias
        if Bbar.shape == (2, 2):  # Cramer's rule: numpy's solve costs more than the physics step
            (a, b), (c, d) = Bbar
            det = a * d - b * c
            return np.array([d * force[0] - b * force[1], a * force[1] - c * force[0]]) / det
        return np.linalg.lstsq(Bbar, force, rcond=None)[0]  # more inputs than pseudo-velocities
