"""Discrete LQR tracking on the linearised tracking-error model (the kinematic baseline a reviewer asks for).

The error is Kanayama's error posture (Kanayama et al. 1990): e = (e1, e2, e3), the reference
minus the robot in the robot frame (``controllers/tracking.py``). Its exact dynamics for a
unicycle driven by (v, omega) after a reference unicycle (v_r, omega_r) are

    e1' = omega e2 - v + v_r cos e3,   e2' = -omega e1 + v_r sin e3,   e3' = omega_r - omega,

and linearised about e = 0, u = u_r (Siciliano et al., "Robotics: Modelling, Planning and
Control", 2009, sec. 11.6.1, linear control of the tracking error)

    e' = A e + B (u - u_r),   A = [[0, omega_r, 0], [-omega_r, 0, v_r], [0, 0, 0]],
    B = [[-1, 0], [0, 0], [0, -1]]   (u = (v, omega)).

The car is a kinematic bicycle, omega = v tan(delta) / L, so its input is u = (v, delta) and
B_car = B [[1, 0], [tan(delta_r) / L, v_r sec^2(delta_r) / L]], delta_r = atan(L omega_r / v_r)
(Rajamani 2012, sec. 2.2; the same model PythonRobotics' LQR and MPC steer). Both are discretised
exactly over the control period h (zero-order hold), and the gain is the discrete LQR's,

    u_k = u_r,k - K e_k,   K = (R + B_d^T P B_d)^-1 B_d^T P A_d,

with P the stabilising solution of the discrete algebraic Riccati equation for the weights Q, R,
re-solved whenever (v_r, omega_r) changes (a gain scheduled on the reference's twist; solved by the
structure-preserving doubling algorithm, :func:`solve_dare`, about 40 us for these sizes against
scipy's 8 ms). At v_r = 0 the linearisation is not stabilisable (e2 cannot be steered: Brockett's
obstruction for the nonholonomic unicycle), so it is taken at a speed of at least ``min_speed``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerContext, ControllerParams, Observation
from wmrsim.controllers.tracking import reference_sample
from wmrsim.kinematics import Twist, pose_error_in_robot_frame
from wmrsim.references import ReferenceSample

_SOURCE = ("Siciliano, Sciavicco, Villani & Oriolo 2009, Robotics: Modelling, Planning and Control, sec. 11.6.1 "
           "(the linearised tracking error); Kanayama et al. 1990 (the error posture); the discrete LQR")


def solve_dare(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, *, tol: float = 1e-12,
               max_iter: int = 60) -> np.ndarray:
    """The stabilising solution P of P = A^T P A - A^T P B (R + B^T P B)^-1 B^T P A + Q.

    Structure-preserving doubling (Chu, Fan, Lin & Wang 2004, "Structure-preserving algorithms for
    periodic discrete-time algebraic Riccati equations"): with G = B R^-1 B^T,
    A_{k+1} = A_k W^-1 A_k, G_{k+1} = G_k + A_k W^-1 G_k A_k^T, H_{k+1} = H_k + A_k^T H_k W^-1 A_k,
    W = I + G_k H_k, from (A, G, Q); H_k -> P quadratically when (A, B) is stabilisable and
    (A, Q^1/2) detectable. Raises ValueError when it does not converge.
    """
    n = A.shape[0]
    eye = np.eye(n)
    a, g, h = A.copy(), B @ np.linalg.solve(R, B.T), Q.copy()
    for _ in range(max_iter):
        w = eye + g @ h
        wa = np.linalg.solve(w, a)
        wg = np.linalg.solve(w, g)
        h_next = h + a.T @ h @ wa
        g = g + a @ wg @ a.T
        a = a @ wa
        if np.max(np.abs(h_next - h)) <= tol * max(1.0, np.max(np.abs(h_next))):
            return 0.5 * (h_next + h_next.T)
        h = h_next
    raise ValueError("the Riccati iteration did not converge: is (A, B) stabilisable?")


def dlqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K, P): the discrete LQR gain of u = -K x for x+ = A x + B u, cost sum x^T Q x + u^T R u."""
    P = solve_dare(A, B, Q, R)
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    return K, P


def zoh(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(A_d, B_d): x' = A x + B u held over h [s], exactly (the matrix exponential of [[A, B], [0, 0]] h)."""
    n, m = B.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A * h, B * h
    phi = expm_small(block)
    return phi[:n, :n], phi[:n, n:]


def expm_small(M: np.ndarray) -> np.ndarray:
    """exp(M) of a small matrix: scaled to norm <= 1/2, an 18-term Taylor series (error below 1e-16
    of the norm), squared back (Moler & Van Loan 2003, "Nineteen dubious ways", method 3). About 20
    us for 7x7, where scipy.linalg.expm takes 0.7 ms."""
    norm = float(np.max(np.sum(np.abs(M), axis=1)))
    squarings = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    X = M / (2.0**squarings)
    eye = np.eye(M.shape[0])
    result = eye + X / 18.0
    for k in range(17, 0, -1):  # Horner: I + X/1 (I + X/2 (I + ...))
        result = eye + (X @ result) / k
    for _ in range(squarings):
        result = result @ result
    return result


@dataclass(frozen=True)
class ErrorModel:
    """The tracking-error model of one robot kind: ``car`` (input (v, delta), wheelbase L [m]) or
    a unicycle (input (v, omega)); :meth:`linearise` gives the continuous (A, B, u_r)."""

    car: bool
    L: float = 0.0
    min_speed: float = 0.1
    #: [rad] the car's steering limit (the input delta is clipped to it before it becomes omega)
    steering_limit: float = math.pi / 2 - 1e-3

    @classmethod
    def of(cls, context: ControllerContext, min_speed: float) -> ErrorModel:
        geometry = context.geometry
        car = geometry is not None and not geometry.can_turn_in_place and geometry.wheelbase is not None
        if not car:
            return cls(car=False, min_speed=min_speed)
        limit = geometry.steering_limit or math.atan(geometry.wheelbase * context.limits.max_curvature)
        return cls(car=True, L=geometry.wheelbase, min_speed=min_speed, steering_limit=limit)

    def speed(self, v_r: float) -> float:
        """The linearisation's speed: v_r, at least ``min_speed`` in magnitude (its sign; + at rest)."""
        return v_r if abs(v_r) >= self.min_speed else math.copysign(self.min_speed, v_r if v_r else 1.0)

    def linearise(self, v_r: float, omega_r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, u_r) about the reference twist: u_r = (v_r, omega_r), or (v_r, delta_r) on the car."""
        v = self.speed(v_r)
        omega = omega_r
        if self.car:  # the same curvature at the floored speed
            omega = omega_r * v / v_r if v_r else 0.0
        A = np.array([[0.0, omega, 0.0], [-omega, 0.0, v], [0.0, 0.0, 0.0]])
        B = np.array([[-1.0, 0.0], [0.0, 0.0], [0.0, -1.0]])
        if not self.car:
            return A, B, np.array([v_r, omega_r])
        delta = math.atan(self.L * omega / v)
        t = math.tan(delta)
        J = np.array([[1.0, 0.0], [t / self.L, v * (1.0 + t * t) / self.L]])  # d(v, omega)/d(v, delta)
        return A, B @ J, np.array([v_r, delta])

    def twist(self, u: np.ndarray) -> Twist:
        """The command (v, omega) of the input u (the car's delta clipped to its steering limit)."""
        if not self.car:
            return Twist(float(u[0]), float(u[1]))
        delta = min(max(float(u[1]), -self.steering_limit), self.steering_limit)
        return Twist(float(u[0]), float(u[0]) * math.tan(delta) / self.L)


class TrackingWeights(ControllerParams):
    """The quadratic cost's weights (per second of tracking: J = integral of e^T Q e + du^T R du dt)."""

    q_along: float = Field(10.0, ge=0, description="weight Q_11 [1/m^2] on the along-track error e1")
    q_cross: float = Field(10.0, ge=0, description="weight Q_22 [1/m^2] on the cross-track error e2")
    q_heading: float = Field(1.0, ge=0, description="weight Q_33 [1/rad^2] on the heading error e3")
    r_speed: float = Field(1.0, gt=0, description="weight R_11 [s^2/m^2] on the speed's deviation from v_r")
    r_turn: float = Field(0.2, gt=0, description="weight R_22 [s^2/rad^2] on omega's deviation from omega_r "
                                                  "(unicycle robots)")
    r_steer: float = Field(2.0, gt=0, description="weight R_22 [1/rad^2] on the steering angle's deviation from "
                                                   "delta_r (the car)")
    min_speed: float = Field(0.1, gt=0, description="floor [m/s] of |v_r| in the linearisation (at rest the error "
                                                    "model is not stabilisable)")

    def Q(self) -> np.ndarray:
        return np.diag([self.q_along, self.q_cross, self.q_heading])

    def R(self, car: bool) -> np.ndarray:
        return np.diag([self.r_speed, self.r_steer if car else self.r_turn])


def error_state(obs: Observation, ref: ReferenceSample) -> np.ndarray:
    """(e1, e2, sin e3): the error posture with the heading error as sin e3, equal to first order
    and continuous across e3 = +-pi (a wrapped e3 jumps there, and a linear law chatters about it
    driving backwards; with sin e3 that point repels, as in Kanayama's law)."""
    e1, e2, e3 = pose_error_in_robot_frame(obs.pose, ref.pose)
    return np.array([e1, e2, math.sin(e3)])


class LQRTrackingParams(TrackingWeights):
    pass


@CONTROLLERS.register("lqr_tracking")
class LQRTracking(Controller):
    """Discrete LQR on the linearised tracking error, the gain scheduled on the reference's twist:

        u = u_r - K(v_r, omega_r) e,   K = dlqr(A_d, B_d, Q, R),

    (A_d, B_d) the error model (:class:`ErrorModel`: the unicycle's in (v, omega), the kinematic
    bicycle's in (v, delta) on the car) held over the control period. The gain is cached per
    reference twist, so a constant reference solves one Riccati equation per case.
    """

    Params = LQRTrackingParams
    description = "discrete LQR on the linearised tracking error, gain scheduled on (v_r, omega_r)"
    reference = _SOURCE
    task_types = ("tracking",)

    def reset(self, context: ControllerContext) -> None:
        super().reset(context)
        self.model = ErrorModel.of(context, self.params.min_speed)
        self._gains: dict[tuple[float, float], tuple[np.ndarray, np.ndarray]] = {}

    def gain(self, v_r: float, omega_r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(K, u_r, A_d - B_d K) at the reference twist (K is 2x3; the closed loop's matrix for checks)."""
        key = (v_r, omega_r)
        A, B, u_r = self.model.linearise(v_r, omega_r)
        if key not in self._gains:
            if len(self._gains) > 4096:
                self._gains.clear()
            A_d, B_d = zoh(A, B, self.context.control_period)
            K, _ = dlqr(A_d, B_d, self.params.Q(), self.params.R(self.model.car))
            self._gains[key] = (K, A_d - B_d @ K)
        K, closed = self._gains[key]
        return K, u_r, closed

    def command(self, obs: Observation, t: float) -> Twist:
        ref = reference_sample(obs, "lqr_tracking")
        K, u_r, _ = self.gain(ref.v, ref.omega)
        return self.model.twist(u_r - K @ error_state(obs, ref))
