"""Linear time-varying MPC on the tracking error: kinematic (``mpc_tracking``) and, for the car, on the
dynamic single-track model with its tyres (``mpc_dynamic``). Needs ``pip install 'wmrsim[mpc]'`` (OSQP).

Each call previews the reference at t_k = t + k h (k = 0..N, the task's trajectory), linearises the
model about it, z_{k+1} = A_k z_k + B_k w_k + c_k (exact zero-order hold over the step h [s];
z = x - x_bar_k, w = u - u_bar_k, the deviations from the reference's state and input), and solves

    min  sum_{k=1}^{N-1} h z_k^T Q z_k + z_N^T P z_N + sum_{k=0}^{N-1} h w_k^T R w_k
    s.t. u_min <= u_k <= u_max,   |u_k - u_{k-1}| <= rate h_k   (u_{-1}: the last command),

condensed in w (the states eliminated) and solved by OSQP (Stellato et al. 2020, "OSQP: an
operator splitting solver for quadratic programs"), warm-started from the last solution shifted by
one step; the first input is commanded (receding horizon: Rawlings, Mayne & Diehl, "Model
Predictive Control: Theory, Computation, and Design", 2nd ed. 2017, ch. 1-2). P is the discrete
Riccati solution at the horizon's last linearisation, so with no active constraint on a constant
reference the first input is exactly the LQR's (``lqr_tracking`` at h). The first step's rate
bound is the limit over one control period (the command moves once per period); h_k = h after it.

Constraints: a unicycle's inputs (v, omega) within +-v_max, +-omega_max, their changes within
a_max and alpha_max; the car's (v, delta) within +-v_max and the steering limit (tightened to
atan(L omega_max / |v_r|), so omega stays within omega_max), their changes within a_max and the
steering rate limit.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import Field

from wmrsim.controllers.base import CONTROLLERS, Controller, ControllerContext, Observation
from wmrsim.controllers.lqr import ErrorModel, TrackingWeights, dlqr, error_state, zoh
from wmrsim.controllers.tracking import reference_sample
from wmrsim.dynamics.single_track import SingleTrack
from wmrsim.kinematics import Twist

_SOURCE = ("Rawlings, Mayne & Diehl 2017, Model Predictive Control (linear time-varying MPC); Stellato et al. "
           "2020, OSQP; the linearised tracking error of Siciliano et al. 2009, sec. 11.6.1")
_DYNAMIC_SOURCE = ("Falcone, Borrelli, Asgari, Tseng & Hrovat 2007, 'Predictive active steering control for "
                   "autonomous vehicle systems' (LTV MPC on the single-track model); Rajamani 2012, sec. 2.3")


def _osqp() -> Any:
    try:
        import osqp
    except ImportError:
        raise ImportError("the MPC controllers need OSQP: pip install 'wmrsim[mpc]'") from None
    return osqp


def osqp_missing() -> str | None:
    """Why the MPC controllers cannot run here (OSQP not installed), or None."""
    try:
        _osqp()
    except ImportError as exc:
        return str(exc)
    return None


class MPCParams(TrackingWeights):
    horizon: int = Field(20, ge=1, le=200, description="prediction horizon N [steps]")
    step: float = Field(0.05, gt=0, description="prediction step h [s]")
    warm_start: bool = Field(True, description="start OSQP from the last solution shifted by one step")
    tolerance: float = Field(1e-5, gt=0, description="OSQP's absolute and relative tolerance [-]")
    max_iterations: int = Field(4000, ge=10, description="OSQP's iteration limit per call [-]")
    reverse: bool = Field(False, description="let the car reverse while the reference drives forward (a "
                                             "unicycle always may)")

    def violated_conditions(self) -> list[str]:
        """q_along, q_cross, q_heading > 0 (without them the tracking error is not in the cost)."""
        return self.not_positive("q_along", "q_cross", "q_heading")


class CondensedQP:
    """The MPC's QP in the inputs' deviations w (N m variables), solved by OSQP.

    The constraint matrix (the boxes and the input differences) is constant; the Hessian's pattern
    is dense and fixed, so each call updates values only (no new factorisation pattern).
    """

    def __init__(self, N: int, m: int, *, tolerance: float, max_iterations: int, warm_start: bool) -> None:
        import scipy.sparse as sparse

        osqp = _osqp()
        self.N, self.m = N, m
        size = N * m
        difference = sparse.eye(size, format="csc") - sparse.eye(size, k=-m, format="csc")
        self._A = sparse.vstack([sparse.eye(size, format="csc"), difference], format="csc")
        rows, cols = np.triu_indices(size)
        order = np.lexsort((rows, cols))  # CSC order: by column, then row
        self._triu = (rows[order], cols[order])
        P = sparse.csc_matrix((np.ones(len(rows)), (rows[order], cols[order])), shape=(size, size))
        # polishing off: OSQP 1.1 prints "Polishing not needed" on every solve without an active set,
        # even with verbose off (osqp/osqp#785), and the tolerance already meets the LQR to 1e-6
        self._solver = osqp.OSQP()
        self._solver.setup(P, np.zeros(size), self._A, -np.ones(2 * size), np.ones(2 * size), verbose=False,
                           eps_abs=tolerance, eps_rel=tolerance, max_iter=max_iterations, polishing=False,
                           warm_starting=warm_start)
        self.warm_start = warm_start
        self._x: np.ndarray | None = None
        self._y: np.ndarray | None = None

    def solve(self, H: np.ndarray | None, f: np.ndarray, lower: np.ndarray, upper: np.ndarray,
              shift: np.ndarray | None) -> tuple[np.ndarray, int, str]:
        """(w, iterations, status) of min 1/2 w^T H w + f^T w, lower <= [w; D w] <= upper (H None: as before).

        ``shift``: the change of u_bar from the last call's horizon to this one (length N m), for
        the warm start (the last solution moved one step on, expressed about the new u_bar)."""
        solver = self._solver
        if H is None:
            solver.update(q=f, l=lower, u=upper)
        else:
            solver.update(Px=H[self._triu], q=f, l=lower, u=upper)
        if self.warm_start and self._x is not None and shift is not None:
            m, size = self.m, self.N * self.m
            x = np.concatenate([self._x[m:], self._x[-m:]]) - shift
            y = np.concatenate([np.concatenate([block[m:], block[-m:]]) for block in (self._y[:size], self._y[size:])])
            solver.warm_start(x=x, y=y)
        result = solver.solve(raise_error=False)
        status = result.info.status
        if result.x is None or not np.all(np.isfinite(result.x)):
            return np.zeros(self.N * self.m), result.info.iter, status
        self._x, self._y = result.x.copy(), result.y.copy()
        return result.x, result.info.iter, status


class _LTVMPC(Controller):
    """Shared receding-horizon loop; subclasses give the model about a reference twist (:meth:`linearise`)."""

    Params = MPCParams
    task_types = ("tracking",)
    name = "mpc"

    @classmethod
    def unavailable(cls) -> str | None:
        return osqp_missing()

    def reset(self, context: ControllerContext) -> None:
        super().reset(context)
        p = self.params
        if context.trajectory is None:
            raise TypeError(f"{self.name} needs a tracking task (ControllerContext.trajectory is None)")
        self.model = ErrorModel.of(context, p.min_speed)
        self.qp = CondensedQP(p.horizon, 2, tolerance=p.tolerance, max_iterations=p.max_iterations,
                              warm_start=p.warm_start)
        #: OSQP's iterations and status of every call (for the warm-start check and the solve-time script)
        self.iterations: list[int] = []
        self.statuses: list[str] = []
        self._u_prev: np.ndarray | None = None
        self._u_bar_prev: np.ndarray | None = None
        self._cache: dict[tuple[float, float, float], tuple[np.ndarray, ...]] = {}
        self._terminal: dict[tuple[float, float], np.ndarray] = {}
        self._condensed: dict[tuple, tuple] = {}
        self._H: np.ndarray | None = None

    # --- the model along the horizon ---------------------------------------------------------
    def linearise(self, v_r: float, omega_r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, x_bar, u_bar): the continuous model about the reference twist (v_r, omega_r) and
        the state and input that keep the robot on it."""
        raise NotImplementedError

    def _sample_model(self, v_r: float, omega_r: float, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`linearise` held over h [s] (A_d, B_d, x_bar, u_bar), cached by (v_r, omega_r, h)."""
        key = (v_r, omega_r, h)
        if key not in self._cache:
            if len(self._cache) > 4096:
                self._cache.clear()
            A, B, x_bar, u_bar = self.linearise(v_r, omega_r)
            self._cache[key] = (*zoh(A, B, h), x_bar, u_bar)
        return self._cache[key]

    def state(self, obs: Observation, e: np.ndarray) -> np.ndarray:
        """The measured state x (the error posture e, and what else the model has)."""
        return e

    def Q(self) -> np.ndarray:
        return self.params.Q()

    def input_bounds(self, u_bar: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(u_min, u_max, rates): the input bounds per step (N, 2) and the inputs' rate limits [unit/s] (2,)."""
        limits = self.context.limits
        N = len(u_bar)
        if not self.model.car:
            high = np.tile([limits.v_max, limits.omega_max], (N, 1))
            return -high, high, np.array([limits.a_max, limits.alpha_max])
        geometry = self.context.geometry
        steer = np.full(N, geometry.steering_limit if geometry.steering_limit else math.atan(
            geometry.wheelbase * limits.max_curvature))
        speed = np.maximum(np.abs(u_bar[:, 0]), 1e-6)
        steer = np.minimum(steer, np.arctan(self.model.L * limits.omega_max / speed))
        high = np.column_stack([np.full(N, limits.v_max), steer])
        low = -high
        if not self.params.reverse:  # forward while the reference drives forward (backward while it reverses)
            low[:, 0] = np.where(u_bar[:, 0] >= 0.0, 0.0, -limits.v_max)
            high[:, 0] = np.where(u_bar[:, 0] >= 0.0, limits.v_max, 0.0)
        rate = geometry.steering_rate_limit if geometry.steering_rate_limit else math.inf
        return low, high, np.array([limits.a_max, rate])

    # --- one call ----------------------------------------------------------------------------
    def command(self, obs: Observation, t: float) -> Twist:
        p = self.params
        ref = reference_sample(obs, self.name)
        N, h, m = p.horizon, p.step, 2
        # the prediction grid: t, then the multiples of h after it (so that consecutive calls share
        # all but the first step's linearisations; the first step is 0 < h_0 <= h long)
        trajectory = self.context.trajectory
        first = (math.floor(t / h + 1e-9) + 1) * h
        samples = [ref] + [trajectory.sample(first + k * h) for k in range(N)]
        keys = (first - t, *((sample.v, sample.omega) for sample in samples))
        condensed = self._condensed.get(keys)
        if condensed is None:  # a new horizon model (a constant reference cycles through a few)
            if len(self._condensed) > 64:
                self._condensed.clear()
            condensed = self._condensed[keys] = self._condense(samples, first - t)
        Phi, Gamma, Psi, WG, x_bar_u_bar, H = condensed
        if H is self._H:
            H = None  # unchanged: OSQP keeps its factorisation
        else:
            self._H = H
        x_bar, u_bar = x_bar_u_bar
        x0 = self.state(obs, error_state(obs, ref))
        free = np.einsum("kij,j->ki", Phi, x0 - x_bar[0]) + Psi  # the prediction with W = 0
        f = 2.0 * np.einsum("kic,ki->c", WG, free)
        # bounds on [W; D W] (D: the input differences, the first against the last command)
        u_min, u_max, rates = self.input_bounds(u_bar)
        u_prev = self._previous_input(obs, u_min[0], u_max[0])
        steps = np.full((N, 1), h)
        steps[0] = self.context.control_period
        delta = rates * steps
        offset = np.vstack([u_prev - u_bar[0], u_bar[:-1] - u_bar[1:]])  # w_k - w_{k-1} = (u_k - u_{k-1}) + this
        lower = np.concatenate([(u_min - u_bar).ravel(), (-delta + offset).ravel()])
        upper = np.concatenate([(u_max - u_bar).ravel(), (delta + offset).ravel()])
        upper = np.maximum(upper, lower)
        shift = None
        if self._u_bar_prev is not None:
            moved = np.vstack([self._u_bar_prev[1:], self._u_bar_prev[-1:]])
            shift = (u_bar - moved).ravel()
        w, iterations, status = self.qp.solve(H, f, lower, upper, shift)
        self.iterations.append(iterations)
        self.statuses.append(status)
        u = np.clip(u_bar[0] + w[:m], u_min[0], u_max[0])
        self._u_prev, self._u_bar_prev = u, u_bar
        return self.model.twist(u)

    def _condense(self, samples: list[Any], h_0: float) -> tuple:
        """(Phi, Gamma, Psi, W Gamma, (x_bar, u_bar), H): the prediction Z = Phi z0 + Gamma W + Psi of
        z_1..z_N and the QP's Hessian H = 2 (Gamma^T W Gamma + R), W the stage and terminal weights."""
        p = self.params
        N, h, m = p.horizon, p.step, 2
        models = [self._sample_model(sample.v, sample.omega, h_0 if k == 0 else h) for k, sample in enumerate(samples[:-1])]
        x_bar = np.array([model[2] for model in models] + [self.linearise(samples[-1].v, samples[-1].omega)[2]])
        u_bar = np.array([model[3] for model in models])
        n = x_bar.shape[1]
        Q, R = self.Q() * h, self.params.R(self.model.car) * h
        Phi = np.empty((N, n, n))
        Gamma = np.zeros((N, n, N * m))
        Psi = np.empty((N, n))
        phi, gamma, psi = np.eye(n), np.zeros((n, N * m)), np.zeros(n)
        for k in range(N):
            A_d, B_d = models[k][0], models[k][1]
            phi, gamma, psi = A_d @ phi, A_d @ gamma, A_d @ psi + (x_bar[k] - x_bar[k + 1])
            gamma[:, k * m:(k + 1) * m] += B_d
            Phi[k], Gamma[k], Psi[k] = phi, gamma, psi
        key = (samples[N - 1].v, samples[N - 1].omega)
        if key not in self._terminal:
            if len(self._terminal) > 4096:
                self._terminal.clear()
            self._terminal[key] = dlqr(A_d, B_d, Q, R)[1]
        weights = np.empty((N, n, n))
        weights[:] = Q
        weights[-1] = self._terminal[key]
        WG = np.einsum("kij,kjc->kic", weights, Gamma)
        stage = np.kron(np.eye(N), R)
        stage[:m, :m] *= h_0 / h  # the first input acts for h_0
        H = 2.0 * (np.einsum("kir,kic->rc", Gamma, WG) + stage)
        return Phi, Gamma, Psi, WG, (x_bar, u_bar), H

    def _previous_input(self, obs: Observation, low: np.ndarray, high: np.ndarray) -> np.ndarray:
        """The last command's input; at the first call the measured one (inside the bounds)."""
        if self._u_prev is not None:
            return self._u_prev
        v, omega = obs.twist
        second = omega
        if self.model.car:
            second = math.atan(self.model.L * omega / v) if abs(v) > 1e-6 else 0.0
        return np.clip(np.array([v, second]), low, high)


@CONTROLLERS.register("mpc_tracking")
class MPCTracking(_LTVMPC):
    """Linear time-varying MPC on the kinematic tracking-error model (the unicycle's in (v, omega);
    the kinematic bicycle's in (v, delta) on the car; :class:`wmrsim.controllers.lqr.ErrorModel`),
    with the scenario's speed, turn-rate, acceleration and the car's steering and steering-rate
    limits as hard constraints."""

    description = "linear time-varying MPC on the kinematic tracking error (OSQP), limits as constraints"
    reference = _SOURCE
    name = "mpc_tracking"

    def linearise(self, v_r: float, omega_r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        A, B, u_r = self.model.linearise(v_r, omega_r)
        return A, B, np.zeros(3), u_r


class MPCDynamicParams(MPCParams):
    min_speed: float = Field(0.5, gt=0, description="floor [m/s] of |v_r| in the linearisation (the tyre model "
                                                    "divides by the speed)")
    q_lateral: float = Field(0.0, ge=0, description="weight [s^2/m^2] on the rear axle's lateral velocity's "
                                                    "deviation from the steady turn's")
    q_yaw_rate: float = Field(0.0, ge=0, description="weight [s^2/rad^2] on the yaw rate's deviation from omega_r")


@CONTROLLERS.register("mpc_dynamic")
class MPCDynamic(_LTVMPC):
    """LTV MPC on the car's dynamic single-track model with linear tyres
    (:class:`wmrsim.dynamics.single_track.SingleTrack`, the scenario's cornering stiffnesses):
    the state x = (e1, e2, e3, s, r), the error posture of P, P's lateral velocity s and the yaw
    rate r (measured: ``Observation.lateral_velocity`` and ``twist.omega``), the input (v, delta).

    Along the reference it expects the steady turn, not the kinematic one: the rear axle slides
    outward at s_ss, so P's velocity points along the reference when the heading is turned in by
    e3_ss = atan(s_ss / v) (with v = v_r cos e3_ss), and the steering needs delta_ss = L r / v
    + K v r (K the understeer gradient). The deviations from that equilibrium are what it weighs.
    Its output is (v, delta) through the command (v, omega = v tan(delta) / L), which the car's
    command map inverts exactly (phi = atan(L omega / v)), so nothing the model knows is lost.
    """

    Params = MPCDynamicParams
    description = "LTV MPC on the car's dynamic single-track model with its tyres (OSQP)"
    reference = _DYNAMIC_SOURCE
    name = "mpc_dynamic"
    needs = frozenset({"single_track"})

    def reset(self, context: ControllerContext) -> None:
        if context.single_track is None:
            raise TypeError("mpc_dynamic needs a car (ControllerContext.single_track is None)")
        super().reset(context)
        self.vehicle: SingleTrack = context.single_track

    def Q(self) -> np.ndarray:
        p = self.params
        return np.diag([p.q_along, p.q_cross, p.q_heading, p.q_lateral, p.q_yaw_rate])

    def state(self, obs: Observation, e: np.ndarray) -> np.ndarray:
        return np.array([*e, obs.lateral_velocity, obs.twist.omega])

    def equilibrium(self, v_r: float, omega_r: float) -> tuple[float, float, float, float]:
        """(v, s, e3, delta) of the steady turn that keeps P on the reference (v_r, omega_r)."""
        v_r = self.model.speed(v_r)
        v, e3 = v_r, 0.0
        for _ in range(6):  # v = v_r cos e3, e3 = atan(s_ss(v) / v): a contraction (|s| << v)
            s, delta = self.vehicle.steady_turn(v, omega_r)
            e3 = math.atan2(s, v)
            v = v_r * math.cos(e3)
        s, delta = self.vehicle.steady_turn(v, omega_r)
        return v, s, e3, delta

    def linearise(self, v_r: float, omega_r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        v, s, e3, delta = self.equilibrium(v_r, omega_r)
        speed, r = self.model.speed(v_r), omega_r
        A = np.zeros((5, 5))
        A[0, 1], A[0, 2] = r, -speed * math.sin(e3)
        A[1, 0], A[1, 2], A[1, 3] = -r, speed * math.cos(e3), -1.0
        A[2, 4] = -1.0
        B = np.zeros((5, 2))
        B[0, 0] = -1.0
        A[3:, 3:], B[3:, :] = self.vehicle.jacobians(v, s, r, delta)
        return A, B, np.array([0.0, 0.0, math.sin(e3), s, r]), np.array([v, delta])
