"""Computed torque with the skid-steer's sliding friction in the model (Kozlowski & Pazderski 2004).

The plain computed torque (``computed_torque``, Fierro & Lewis 1997) forms Mbar = S^T M S and the
bias from the MJCF; it knows nothing of the friction at the tyres, which on a skid-steer is the
largest force there is: turning in place, every wheel slides sideways and the floor resists with a
yaw moment of about mu N times the half wheelbase per wheel. This loop adds that friction to the
model (Kozlowski & Pazderski 2004, "Modeling and control of a 4-wheel skid-steering mobile robot":
friction forces F_i = mu N_i sign(v_i) at each wheel, here with a smoothed sign):

  tau = Bbar^-1 (Mbar u + Vbar nu + Fbar - Q_f(nu)),   Q_f = sum_i J_i^T F_i,
  F_i = -mu N_i s_i / sqrt(|s_i|^2 + eps^2),            s_i = J_i nu_c

with s_i the sliding velocity (longitudinal, lateral) [m/s] that the robot adapter's kinematic model
implies at contact i (``Robot.contact_slip_map``: the ICR model's lateral x_i omega and, with
chi > 1, longitudinal (chi - 1) b omega), N_i the static normal loads, mu the floor's friction and
eps [m/s] the width of the smoothed sign. It is evaluated at the target nu_c by default (a
feed-forward): evaluated at the measured nu, a wheel at rest sees no friction in the model while the
floor holds it with up to mu N (static friction), and the robot sticks until the velocity error
alone breaks it loose. With chi = 1 (the differential-drive model) Q_f is
Kozlowski and Pazderski's resistive yaw moment -sum_i mu N_i x_i sign(x_i omega). Everything robot-
specific comes from the adapter; robots whose model assumes rolling (no slip map) are refused.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from enum import Enum

from pydantic import Field

from wmrsim.dynamics.base import INNER_LOOPS
from wmrsim.dynamics.computed_torque import ComputedTorque, ComputedTorqueParams, reduced_dynamics_mjcf
from wmrsim.kinematics import Pose, Twist
from wmrsim.robots.base import SLIP_MODEL, Robot

if TYPE_CHECKING:
    from wmrsim.plants import MuJoCoPlant


class FrictionAt(str, Enum):
    command = "command"
    measured = "measured"


class FrictionTorqueParams(ComputedTorqueParams):
    mu: float | None = Field(None, gt=0, description="the floor friction coefficient the model assumes [-]; "
                             "null: the one MuJoCo uses for the tyres' contacts (the scenario's surface)")
    slip_velocity: float = Field(0.003, gt=0, description="eps [m/s]: the smoothed sign s / sqrt(s^2 + eps^2) "
                                 "reaches 0.89 at s = 2 eps (a wheel 0.131 m off the axis slides at 2 eps "
                                 "when the robot turns at 0.05 rad/s)")
    friction_at: FrictionAt = Field(FrictionAt.command, description="the pseudo-velocities the friction term is "
                                    "evaluated at: the target nu_c (feed-forward; it breaks a wheel loose from "
                                    "static friction before it moves) or the measured nu (stuck until the "
                                    "feedback alone overcomes mu N)")
    friction_scale: float = Field(1.0, ge=0, description="multiplies the friction term [-] (0: plain computed "
                                  "torque; a wrong mu models a wrong friction estimate)")


def contact_friction(model: mujoco.MjModel, geom: int, other: int) -> float:
    """The sliding friction [-] MuJoCo uses for a contact of ``geom`` with ``other``: the higher
    priority geom's, or the larger of the two at equal priority."""
    p1, p2 = model.geom_priority[geom], model.geom_priority[other]
    if p1 != p2:
        return float(model.geom_friction[geom if p1 > p2 else other, 0])
    return float(max(model.geom_friction[geom, 0], model.geom_friction[other, 0]))


def friction_force(J: np.ndarray, N: np.ndarray, mu: float, nu: np.ndarray, eps: float) -> np.ndarray:
    """Q_f = sum_i J_i^T F_i [generalized force over nu]: the smoothed Coulomb friction at each contact."""
    s = J @ nu  # (n, 2) sliding velocities
    scale = -mu * N / np.sqrt(np.sum(s * s, axis=1) + eps * eps)
    return np.einsum("ikj,ik->j", J, s * scale[:, None])


def friction_term(contacts, mu: float, eps2: float, a0: float, a1: float) -> tuple[float, float]:
    """Q_f = sum_i J_i^T F_i [N, N m] at the pseudo-velocities (a0, a1), contact by contact
    (:func:`friction_force` in plain floats): each row of ``contacts`` is J_i (2x2, row-major) and the
    load N_i [N]. Lists on the Python path, an array in the compiled kernel, which compiles it."""
    q0 = q1 = 0.0
    for n in range(len(contacts)):
        j00, j01, j10, j11, load = contacts[n][0], contacts[n][1], contacts[n][2], contacts[n][3], contacts[n][4]
        s0, s1 = j00 * a0 + j01 * a1, j10 * a0 + j11 * a1
        scale = -mu * load / math.sqrt(s0 * s0 + s1 * s1 + eps2)
        w0, w1 = s0 * scale, s1 * scale
        q0 += j00 * w0 + j10 * w1
        q1 += j01 * w0 + j11 * w1
    return q0, q1


@INNER_LOOPS.register("computed_torque_friction")
class FrictionComputedTorque(ComputedTorque):
    """Computed torque plus the tyres' sliding friction (Kozlowski & Pazderski 2004), smoothed sign."""

    Params = FrictionTorqueParams
    needs = frozenset({SLIP_MODEL})
    description = ("computed torque with the tyres' sliding friction in the model: "
                   "tau = Bbar^-1 (Mbar u + Vbar v + Fbar - Q_f) (Kozlowski & Pazderski 2004)")

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot, *,
              input_limits: np.ndarray | None = None) -> None:
        super().reset(model, data, robot, input_limits=input_limits)
        slip = robot.contact_slip_map()
        if slip is None:
            raise ValueError(f"computed_torque_friction needs a robot whose kinematic model slides; robot "
                             f"{robot.name!r} assumes rolling without slipping (use computed_torque)")
        self._J, self._N, geoms = slip
        #: per contact (J_00, J_01, J_10, J_11, N): :func:`friction_term`'s rows
        self._contacts = [(*J.ravel().tolist(), float(N)) for J, N in zip(self._J, self._N)]
        if self.params.mu is not None:
            self.mu = self.params.mu
        else:
            floor = model.geom("floor").id
            self.mu = float(np.mean([contact_friction(model, g, floor) for g in geoms]))

    def friction(self, nu: np.ndarray) -> np.ndarray:
        """Q_f(nu): the model's friction force over the pseudo-velocities [N, N m]."""
        return self.params.friction_scale * friction_force(self._J, self._N, self.mu, nu, self.params.slip_velocity)

    def step_inputs(self, v_c: float, omega_c: float, dv_c: float, domega_c: float, plant: "MuJoCoPlant") -> list[float]:
        """:meth:`inputs` in plain floats (the runner's hot path): the sparse computed torque minus Q_f."""
        if self._sparse is None:
            return super().step_inputs(v_c, omega_c, dv_c, domega_c, plant)
        (f0, f1), Bbar, target = self._sparse_terms(v_c, omega_c, dv_c, domega_c, plant)
        a0, a1 = target if self.params.friction_at is FrictionAt.command else (plant.v, plant.omega)
        q0, q1 = friction_term(self._contacts, self.mu, self.params.slip_velocity ** 2, a0, a1)
        k = self.params.friction_scale
        return self._add_feedforward(self._solve((f0 - k * q0, f1 - k * q1), Bbar), target)

    def inputs(self, command: Twist, command_rate: Twist, measured: Twist, pose: Pose) -> np.ndarray:
        robot = self.robot
        target, target_rate = robot.velocity_target(command, command_rate)
        nu = robot.pseudo_velocity(self.data, measured)
        u = target_rate + self._gains * (target - nu)
        Mbar, bias, Bbar = reduced_dynamics_mjcf(self.model, self.data, robot, nu, pose=pose, M=self._M)
        at = target if self.params.friction_at is FrictionAt.command else nu
        out = np.linalg.solve(Bbar, Mbar @ u + bias - self.friction(np.asarray(at)))
        if self._coulomb.any():
            out = out + self._feedforward(robot.actuator_rates(robot.velocity_map(self.data, pose) @ target))
        return out
