"""Per-actuator PI baseline: no model of the robot at all.

The commanded twist is mapped to the robot's pseudo-velocity target nu_c (``Robot.velocity_target``)
and through S (rolling without slipping) to the rates of the actuated transmissions; each
wheel-torque input runs tau_i = k_p e_i + k_i integral(e_i) on its rate error e_i [rad/s], with
the integral frozen while the input saturates (anti-windup) at the limits actually applied: the
actuator ranges narrowed by the scenario's ``limits.wheel_torque``. A steering-torque input tracks
an angle instead: tau = steer_k_p (phi_c - phi) + steer_k_d (phi_dot_c - phi_dot), a PD servo; a
position-servo input gets its set point.
"""

from __future__ import annotations

import mujoco
import numpy as np
from pydantic import Field

from wmrsim.dynamics.base import INNER_LOOPS, InnerLoop, InnerLoopParams
from wmrsim.kinematics import Pose, Twist
from wmrsim.robots.base import STEERING_TORQUE, Robot


class PIDParams(InnerLoopParams):
    k_p: float = Field(1.0, ge=0, description="proportional gain [N m s/rad]")
    k_i: float = Field(10.0, ge=0, description="integral gain [N m/rad]")
    steer_k_p: float = Field(1.0, ge=0, description="steering angle gain [N m/rad] (robots with a steering input)")
    steer_k_d: float = Field(0.06, ge=0, description="steering rate gain [N m s/rad] (robots with a steering input)")


def speed_pi(k_p, k_i, dt, integral, target0, target1, rate0, rate1, lo0, hi0, lo1, hi1):
    """Two wheel-speed PI loops: tau = k_p e + k_i integral(e), e = target - rate [rad/s], the integral
    (``integral``, updated) frozen while tau lies outside (lo, hi) [N m] (anti-windup); returns the two
    torques. Plain floats: the Python path calls it as it is, the compiled kernel compiles it."""
    e0, e1 = target0 - rate0, target1 - rate1
    tau0, tau1 = k_p * e0 + k_i * integral[0], k_p * e1 + k_i * integral[1]
    if lo0 < tau0 < hi0:
        integral[0] += e0 * dt
    if lo1 < tau1 < hi1:
        integral[1] += e1 * dt
    return tau0, tau1


@INNER_LOOPS.register("pid")
class SpeedPI(InnerLoop):
    """Per-wheel speed PI on the rates that realise v_c, PD on a steering angle (baseline for computed torque)."""

    Params = PIDParams
    description = "per-wheel speed PI with anti-windup, steering-angle PD (model-free baseline)"

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, robot: Robot, *,
              input_limits: np.ndarray | None = None) -> None:
        super().reset(model, data, robot, input_limits=input_limits)
        self._integral = np.zeros(model.nu)
        self._dt = self.period if self.period is not None else model.opt.timestep
        self._angle = np.array([kind == STEERING_TORQUE for kind in robot.input_kinds], dtype=bool)
        #: the scalar path (:meth:`step_inputs`): per input, its transmission rate as weights on the map
        #: dofs (``Robot.rates`` of S nu_c); None (the array path) for a steered robot, a servo, an angle
        #: input, or anything but two inputs
        self._weights = None
        servo, _ = robot.servo_inputs()
        if model.nu == 2 and robot.nu_is_twist and not self._angle.any() and not len(servo) \
                and type(robot).update_command is Robot.update_command:
            self._weights = robot.rate_weights()

    def step_inputs(self, v_c: float, omega_c: float, dv_c: float, domega_c: float, plant) -> list[float]:
        """:meth:`inputs` in plain floats (nu = (v, omega): the command is the target), for the runner's
        hot path and the compiled kernel, which runs the same :func:`speed_pi`."""
        if self._weights is None:
            return super().step_inputs(v_c, omega_c, dv_c, domega_c, plant)
        col0, col1, _ = self.robot.sparse_maps(self.data, plant.q, plant.theta, (plant.v, plant.omega))
        targets = []
        for weights in self._weights:
            rate = 0.0
            for k, w in weights:
                rate += w * (col0[k] * v_c + col1[k] * omega_c)
            targets.append(rate)
        rates = self.robot.rates(plant.qd)
        p, lo, hi = self.params, self.input_limits[:, 0], self.input_limits[:, 1]
        return list(speed_pi(p.k_p, p.k_i, self._dt, self._integral, targets[0], targets[1], rates[0], rates[1],
                             float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])))

    def inputs(self, command: Twist, command_rate: Twist, measured: Twist, pose: Pose) -> np.ndarray:
        robot = self.robot
        nu_c, _ = robot.velocity_target(command, command_rate)
        target = robot.actuator_rates(robot.velocity_map(self.data, pose) @ nu_c)
        error = target - robot.actuator_rates(self.data.qvel)
        tau = self.params.k_p * error + self.params.k_i * self._integral
        if self._angle.any():
            _, angle_target = robot.position_target()
            angle_error = angle_target - robot.positions(self.data)
            tau[self._angle] = self.params.steer_k_p * angle_error + self.params.steer_k_d * error[self._angle]
        servo, set_points = robot.servo_inputs()
        tau[servo] = set_points  # position servos get their set points
        # freeze the integral where the input is clipped to the limits the runner applies
        free = (tau > self.input_limits[:, 0]) & (tau < self.input_limits[:, 1]) & ~self._angle
        free[servo] = False
        self._integral += np.where(free, error * self._dt, 0.0)
        return tau
