"""Optional compiled kernel: one control period of the MuJoCo closed loop in numba.

:class:`wmrsim.runner.ClosedLoop` runs each physics step in Python (``MuJoCoPlant.sense``,
``CommandShaper.advance``, ``ComputedTorque.step_inputs``, ``MuJoCoPlant.actuate``/``advance``).
Where the loop qualifies (:func:`plan`), this module runs the same steps of one control period in
compiled code, in the same floating-point order, calling MuJoCo's C API (``mj_step1``,
``mj_mulM``, ``mj_step2``) from the ``libmujoco`` of the ``mujoco`` wheel:

  step1 (not on the period's first step, which ``observe()`` sensed) -> pose, twist, lateral
  velocity of the free joint -> divergence checks -> first-order hold and rate limit of the command
  -> computed torque tau = Bbar^-1 (Mbar u + Vbar nu + Fbar [- Q_f]) with u = dnu_c/dt + K (nu_c - nu)
  (Fierro & Lewis 1997; the friction term Q_f of Kozlowski & Pazderski 2004 for
  ``computed_torque_friction``) -> input limits -> ctrl -> record -> step2.

The Python path stays the reference (tests/test_compiled.py checks that both record the same
trajectories); this is an accelerator. It is used when numba is installed (``pip install
'wmrsim[jit]'``) and the environment variable ``WMRSIM_JIT`` is not ``0``; numba is imported only
when a loop qualifies, so a plain install never loads it.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import importlib.util
import math
import os
import warnings
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from wmrsim.plants import _BAD_STATE_WARNINGS, RUNAWAY_FACTOR, MuJoCoPlant

if TYPE_CHECKING:
    from wmrsim.runner import ClosedLoop

#: set to "0" to run the Python path even where the kernel applies
JIT_ENV = "WMRSIM_JIT"

# kernel status codes
OK, DONE, NOT_FINITE, TIPPED, RUNAWAY, BAD_INPUTS, RESET = range(7)

_kernel: Any = None  # the compiled (sense, period), built on first use


@functools.cache
def _numba_installed() -> bool:
    return importlib.util.find_spec("numba") is not None


def available() -> bool:
    """Whether the kernel may be used: numba importable and ``WMRSIM_JIT`` not ``"0"``."""
    return os.environ.get(JIT_ENV, "1") != "0" and _numba_installed()


def _why_not(loop: "ClosedLoop") -> str | None:
    """Why ``loop`` cannot use the kernel, or None when it can (cheap; imports nothing)."""
    from wmrsim.dynamics.computed_torque import ComputedTorque
    from wmrsim.dynamics.friction_torque import FrictionComputedTorque
    from wmrsim.robots.base import Robot

    sim, inner, robot = loop.sim, loop.inner, loop.robot
    if type(sim) is not MuJoCoPlant:
        return "not the MuJoCo plant"
    if sim.motor is not None or sim.friction is not None or sim.pushes is not None:
        return "motor model, friction patches or pushes"
    if loop.odometer is not None or loop.measurement_delay is not None or loop.command_delay is not None:
        return "sensing or delay"
    if loop.scenario.limits.profile_limited or loop._map_command is not None:
        return "speed-profile limits or a robot command map"
    if type(inner) not in (ComputedTorque, FrictionComputedTorque):
        return f"inner loop {type(inner).__name__}"
    if inner._sparse is None or inner._sparse.servo >= 0 or inner._theta is not None or loop.model.nu != 2:
        return "not the exact MJCF model with two torque inputs"
    if sim._mapped_torques or type(robot).input_torques is not Robot.input_torques:
        return "robot maps its recorded torques"
    if robot.sparse_coefficients() is None:
        return f"robot {robot.name!r} has no coefficient table"
    if not _table_matches(loop):
        return "the coefficient table disagrees with sparse_maps"
    return None


def _table_matches(loop: "ClosedLoop") -> bool:
    """Check the robot's table against its Python maps (``sparse_maps``, ``rates``, identity nu) at a few states."""
    robot, data = loop.robot, loop.data
    K, rate_dofs = robot.sparse_coefficients()
    if K.shape != (len(robot.map_dofs), 10) or len(rate_dofs) != 2:
        return False
    rng = np.random.default_rng(0)
    qd = rng.normal(size=loop.model.nv).tolist()
    q = data.qpos.tolist()
    for theta, n0, n1 in ((0.3, 0.7, -1.3), (-2.9, -0.2, 2.1), (1.7, 1.1, 0.4)):
        c, s = math.cos(theta), math.sin(theta)
        col0, col1, rate = robot.sparse_maps(data, q, theta, (n0, n1))
        vw, w2 = n0 * n1, n1 * n1
        for k, row in enumerate(K.tolist()):
            if ((row[0] + row[1] * c) + row[2] * s != col0[k] or (row[3] + row[4] * c) + row[5] * s != col1[k]
                    or (row[6] * vw * c + row[7] * vw * s) + (row[8] * w2 * c + row[9] * w2 * s) != rate[k]):
                return False
        if (robot.measured_nu(data, qd, n0, n1) != (n0, n1) or robot.nu_target(n0, n1, 0.5, -0.5) != (n0, n1, 0.5, -0.5)
                or robot.angle_target(data, q) is not None):
            return False
    rates = [_mean(qd, dofs) for dofs in rate_dofs]
    return rates == robot.rates(qd)


def _mean(qd: list[float], dofs: tuple[int, ...]) -> float:
    """The kernel's joint rate: qvel summed over ``dofs`` in order, divided by their count."""
    total = qd[dofs[0]]
    for k in dofs[1:]:
        total += qd[k]
    return total / len(dofs) if len(dofs) > 1 else total


def plan(loop: "ClosedLoop") -> "Kernel | None":
    """The kernel for ``loop`` where it qualifies and :func:`available`; None: the Python path."""
    if not available() or _why_not(loop) is not None:
        return None
    try:
        return Kernel(loop)
    except (ImportError, OSError, RuntimeError) as exc:  # numba or libmujoco unusable: the Python path
        warnings.warn(f"wmrsim.compiled: the compiled kernel is off ({exc}); set {JIT_ENV}=0 to silence this",
                      RuntimeWarning, stacklevel=2)
        return None


def _build() -> Any:
    """Compile (or load from numba's cache) the period kernel; needs numba."""
    import llvmlite.binding as llvm
    import numba
    from numba import types

    libs = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
    if not libs:
        raise ImportError("libmujoco.so not found beside the mujoco package")
    llvm.load_library_permanently(libs[0])
    # pointers are passed as integers (x86-64 / aarch64 pass both in the same registers)
    global _step1, _step2, _mul_m, _sense_jit
    _step1 = types.ExternalFunction("mj_step1", types.void(types.uintp, types.uintp))
    _step2 = types.ExternalFunction("mj_step2", types.void(types.uintp, types.uintp))
    _mul_m = types.ExternalFunction("mj_mulM", types.void(types.uintp, types.uintp, types.uintp, types.uintp))
    _sense_jit = numba.njit(cache=True)(_sense)
    return _sense_jit, numba.njit(cache=True)(_period)


_step1 = _step2 = _mul_m = _sense_jit = None  # MuJoCo's C functions and the compiled _sense, set by _build


def _sense(m, d, ints, fl, qpos, qvel, xmat, out):
    """MuJoCoPlant.sense: mj_step1, the readout into ``out`` and the divergence checks; a status."""
    a, dd, base = ints[0], ints[1], ints[5]
    _step1(m, d)
    w, x, y, z = qpos[a + 3], qpos[a + 4], qpos[a + 5], qpos[a + 6]
    theta = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    c, s = math.cos(theta), math.sin(theta)
    vx, vy = qvel[dd], qvel[dd + 1]
    px, py = qpos[a], qpos[a + 1]
    v, omega = c * vx + s * vy, qvel[dd + 5]
    out[0], out[1], out[2], out[3], out[4], out[5] = px, py, theta, v, omega, -s * vx + c * vy
    if not math.isfinite(v + omega + px + py + theta):
        return NOT_FINITE
    if not xmat[base * 9 + 8] >= 0.5:
        return TIPPED
    if abs(v) > fl[3] or abs(omega) > fl[4]:
        return RUNAWAY
    return OK


def _period(m, d, ints, fl, K, dofs, bgain, rdofs, rcount, contacts, shaper, qpos, qvel, ctrl, bias, passive,
           xmat, clock, acc, Ma, out, cols, saturated, inputs, rates, qrows, i, limited):
    """Physics steps from step ``i`` to the next control instant; (status, step reached).

    ``ints``, ``fl``: the loop's constants (:class:`Kernel`); ``K``, ``dofs``, ``bgain``: the robot's
    S and S_dot nu tables on its map dofs and B on them; ``rdofs``, ``rcount``: the joints whose mean
    rate each input's is; ``contacts``: (J_i flattened, N_i) of the friction term; ``shaper``:
    (v_c, omega_c, from, target, step), updated; qpos ... xmat, ``clock`` (mjData.time): views of
    MjData; ``cols``, ``saturated``, ``inputs``, ``rates``, ``qrows``: the trajectory, row i on.
    """
    every, n_steps, friction = ints[2], ints[3], ints[4]
    dt, k_v, k_omega = fl[0], fl[1], fl[2]
    mu, eps2, k_f, at_command, dv_max, dw_max = fl[5], fl[6], fl[7], fl[8], fl[9], fl[10]
    lo0, hi0, lo1, hi1 = fl[11], fl[12], fl[13], fl[14]
    nmap = dofs.shape[0]
    t = i * dt
    for j in range(every):
        # ---- MuJoCoPlant.sense (the first step's state is the one observe() sensed into ``out``)
        if j > 0:
            status = _sense_jit(m, d, ints, fl, qpos, qvel, xmat, out)
            if status != OK:
                return status, i
        px, py, theta, v, omega, lateral = out[0], out[1], out[2], out[3], out[4], out[5]
        c, s = math.cos(theta), math.sin(theta)
        # ---- CommandShaper.advance (first-order hold, rate limit)
        shaper[6] += 1.0
        fraction = shaper[6] / every
        v0, w0, v1, w1 = shaper[2], shaper[3], shaper[4], shaper[5]
        if fraction < 1.0:
            v1, w1 = v0 + fraction * (v1 - v0), w0 + fraction * (w1 - w0)
        pv, pw = shaper[0], shaper[1]
        dv, dw = v1 - pv, w1 - pw
        scale = max(abs(dv) / dv_max, abs(dw) / dw_max, 1.0)
        v_c, omega_c = pv + dv / scale, pw + dw / scale
        shaper[0], shaper[1] = v_c, omega_c
        dv_c, domega_c = (v_c - pv) / dt, (omega_c - pw) / dt
        # ---- ComputedTorque._sparse_terms (nu_c = v_c, nu = measured twist)
        u0 = dv_c + k_v * (v_c - v)
        u1 = domega_c + k_omega * (omega_c - omega)
        vw, w2 = v * omega, omega * omega
        for k in range(nmap):
            col0 = (K[k, 0] + K[k, 1] * c) + K[k, 2] * s
            col1 = (K[k, 3] + K[k, 4] * c) + K[k, 5] * s
            rate = (K[k, 6] * vw * c + K[k, 7] * vw * s) + (K[k, 8] * w2 * c + K[k, 9] * w2 * s)
            acc[dofs[k]] = col0 * u0 + col1 * u1 + rate
        _mul_m(m, d, Ma.ctypes.data, acc.ctypes.data)
        f0 = f1 = 0.0
        b00 = b01 = b10 = b11 = 0.0
        for k in range(nmap):
            col0 = (K[k, 0] + K[k, 1] * c) + K[k, 2] * s
            col1 = (K[k, 3] + K[k, 4] * c) + K[k, 5] * s
            dof = dofs[k]
            g = Ma[dof] + bias[dof] - passive[dof]
            f0 += col0 * g
            f1 += col1 * g
        for k in range(nmap):  # Bbar = S^T B, input by input as in the Python path
            col0 = (K[k, 0] + K[k, 1] * c) + K[k, 2] * s
            col1 = (K[k, 3] + K[k, 4] * c) + K[k, 5] * s
            if bgain[0, k] != 0.0:
                b00 += col0 * bgain[0, k]
                b10 += col1 * bgain[0, k]
        for k in range(nmap):
            col0 = (K[k, 0] + K[k, 1] * c) + K[k, 2] * s
            col1 = (K[k, 3] + K[k, 4] * c) + K[k, 5] * s
            if bgain[1, k] != 0.0:
                b01 += col0 * bgain[1, k]
                b11 += col1 * bgain[1, k]
        # ---- FrictionComputedTorque: minus the smoothed Coulomb friction Q_f
        if friction:
            a0, a1 = (v_c, omega_c) if at_command != 0.0 else (v, omega)
            q0 = q1 = 0.0
            for n in range(contacts.shape[0]):
                j00, j01, j10, j11, load = contacts[n, 0], contacts[n, 1], contacts[n, 2], contacts[n, 3], contacts[n, 4]
                s0, s1 = j00 * a0 + j01 * a1, j10 * a0 + j11 * a1
                fs = -mu * load / math.sqrt(s0 * s0 + s1 * s1 + eps2)
                g0, g1 = s0 * fs, s1 * fs
                q0 += j00 * g0 + j10 * g1
                q1 += j01 * g0 + j11 * g1
            f0, f1 = f0 - k_f * q0, f1 - k_f * q1
        # ---- ComputedTorque._solve (Cramer's rule), MuJoCoPlant.actuate
        det = b00 * b11 - b01 * b10
        raw0, raw1 = (b11 * f0 - b01 * f1) / det, (b00 * f1 - b10 * f0) / det
        out[6], out[7] = raw0, raw1
        if not math.isfinite(raw0 + raw1):
            return BAD_INPUTS, i
        tau0 = lo0 if lo0 > raw0 else raw0
        tau0 = hi0 if hi0 < tau0 else tau0
        tau1 = lo1 if lo1 > raw1 else raw1
        tau1 = hi1 if hi1 < tau1 else tau1
        ctrl[0], ctrl[1] = tau0, tau1
        # ---- record the row
        cols[0, i], cols[1, i], cols[2, i], cols[3, i], cols[4, i] = t, px, py, theta, v
        cols[5, i], cols[6, i], cols[7, i], cols[8, i] = omega, lateral, v_c, omega_c
        saturated[i] = limited or tau0 != raw0 or tau1 != raw1
        inputs[i, 0], inputs[i, 1] = tau0, tau1
        for r in range(2):
            total = qvel[rdofs[r, 0]]
            for e in range(1, rcount[r]):
                total += qvel[rdofs[r, e]]
            rates[i, r] = total / rcount[r] if rcount[r] > 1 else total
        qrows[i, :] = qpos
        if i == n_steps:
            return DONE, i
        # ---- MuJoCoPlant.advance
        before = clock[0]
        _step2(m, d)
        if clock[0] < before:
            return RESET, i
        i += 1
        t = i * dt
    return OK, i




class Kernel:
    """The compiled period of one :class:`~wmrsim.runner.ClosedLoop` (tables and views resolved once).

    :meth:`apply` stands for the physics steps of ``ClosedLoop.apply`` after ``set_target``. The
    trajectory's base columns become rows of one (9, n) buffer the kernel writes.
    """

    def __init__(self, loop: "ClosedLoop") -> None:
        global _kernel
        if _kernel is None:
            _kernel = _build()
        self._sense, self.period = _kernel
        model, data, robot, sim, inner = loop.model, loop.data, loop.robot, loop.sim, loop.inner
        K, rate_dofs = robot.sparse_coefficients()
        self.K = np.ascontiguousarray(K, dtype=float)
        self.dofs = np.array(robot.map_dofs, dtype=np.int64)
        self.bgain = np.zeros((2, len(self.dofs)))
        for a, entries in enumerate(inner._sparse.B):
            for k, gain in entries:
                self.bgain[a, k] = gain
        width = max(len(r) for r in rate_dofs)
        self.rdofs = np.array([list(r) + [r[0]] * (width - len(r)) for r in rate_dofs], dtype=np.int64)
        self.rcount = np.array([len(r) for r in rate_dofs], dtype=np.int64)
        friction = hasattr(inner, "_flat")
        self.contacts = (np.array([[*J, N] for J, N in inner._flat], dtype=float) if friction
                         else np.zeros((0, 5)))
        p = inner.params
        limits = loop.scenario.limits
        self.ints = np.array([sim._free_qpos, sim._free_dof, loop.every, loop.n_steps, int(friction),
                              robot.base_body_id], dtype=np.int64)
        from wmrsim.dynamics.friction_torque import FrictionAt

        self.floats = np.array([
            loop.dt, p.k_v, p.k_omega, sim._runaway[0], sim._runaway[1],
            inner.mu if friction else 0.0, p.slip_velocity ** 2 if friction else 0.0,
            p.friction_scale if friction else 0.0, float(friction and p.friction_at is FrictionAt.command),
            loop.shaper._dv_max, loop.shaper._dw_max, sim.low[0], sim.high[0], sim.low[1], sim.high[1]])
        self.m, self.d, self.sim, self.data = model._address, data._address, sim, data
        self.qpos, self.qvel, self.ctrl = data.qpos, data.qvel, data.ctrl
        self.bias, self.passive, self.xmat = data.qfrc_bias, data.qfrc_passive, data.xmat.reshape(-1)
        # data.time is a float property: view it in place (mjData keeps ``time`` just before ``energy``)
        self.clock = np.ctypeslib.as_array((ctypes.c_double * 1).from_address(data.energy.ctypes.data - 8))
        now, data.time = data.time, 1234.5678  # check the view with a value it cannot hold by chance
        found = self.clock[0] == 1234.5678
        data.time = now
        if not found:
            raise RuntimeError("cannot locate mjData.time (the layout of mjData changed)")
        self.acc, self.Ma = np.zeros(model.nv), np.zeros(model.nv)
        self.out = np.zeros(8)
        self.shaper = np.zeros(7)
        traj = loop._trajectory
        self.names = ("t", "x", "y", "theta", "v", "omega", "lateral_velocity", "v_cmd", "omega_cmd")  # the kernel's rows
        self.cols = np.zeros((len(self.names), len(traj.t)))
        for k, name in enumerate(self.names):
            setattr(traj, name, self.cols[k])
        self.traj = traj
        sim.sense = self.sense  # observe() senses through the kernel too

    def sense(self) -> str | None:
        """``MuJoCoPlant.sense`` compiled: step1, the plant's x, y, theta, v, omega, lateral; the divergence reason or None."""
        status = self._sense(self.m, self.d, self.ints, self.floats, self.qpos, self.qvel, self.xmat, self.out)
        sim = self.sim
        sim.x, sim.y, sim.theta, sim.v, sim.omega, sim.lateral = self.out[:6].tolist()
        return None if status == OK else self.reason(status, None)

    def apply(self, loop: "ClosedLoop") -> None:
        """Run the physics steps of one control period from ``loop.step`` (the shaper's target set)."""
        shaper, state, sim, traj, i = loop.shaper, self.shaper, loop.sim, self.traj, loop.step
        state[0], state[1] = shaper.v, shaper.omega
        (state[2], state[3]), (state[4], state[5]) = shaper._from, shaper._target
        state[6] = shaper._step
        status, j = self.period(self.m, self.d, self.ints, self.floats, self.K, self.dofs, self.bgain, self.rdofs,
                                self.rcount, self.contacts, state, self.qpos, self.qvel, self.ctrl, self.bias,
                                self.passive, self.xmat, self.clock, self.acc, self.Ma, self.out, self.cols,
                                traj.saturated, traj.inputs, traj.joint_rates, traj.qpos, i,
                                shaper.curvature_saturated)
        shaper.v, shaper.omega, shaper._step = float(state[0]), float(state[1]), int(state[6])
        out = self.out.tolist()
        sim.x, sim.y, sim.theta, sim.v, sim.omega, sim.lateral = out[:6]
        if status == OK:
            loop.step = j
        elif status == DONE:
            loop.step, loop.done = j, True
        else:
            loop._diverge(self.reason(status, loop), j * loop.dt + loop.dt if status == RESET else j * loop.dt,
                          j + 1 if status == RESET else j)

    def reason(self, status: int, loop: "ClosedLoop | None") -> str:
        """The divergence reason, worded as the Python path's (``MuJoCoPlant``)."""
        out = self.out.tolist()
        v, omega, raw0, raw1 = out[3], out[4], out[6], out[7]
        if status == NOT_FINITE:
            return "state is not finite (NaN or inf)"
        if status == TIPPED:
            return "robot tipped over (base tilted more than 60 degrees)"
        if status == RUNAWAY:
            return (f"runaway state (v={v:.3g} m/s, omega={omega:.3g} rad/s beyond "
                    f"{RUNAWAY_FACTOR:g}x the limits)")
        if status == BAD_INPUTS:
            return f"inner loop returned non-finite inputs {[raw0, raw1]}"
        bad = ", ".join(name for name, w in _BAD_STATE_WARNINGS if self.data.warning[w].number > 0)
        return f"MuJoCo found an unstable state ({bad or 'unknown'}) and reset it"


# ---------------------------------------------------------------------------------------------
# the kinematic twin: one control period of the pose-only kinematic plant


_twin_kernel: Any = None  # the compiled twin period, built on first use


def plan_twin(loop: "ClosedLoop") -> "TwinKernel | None":
    """The compiled period of the pose-only kinematic twin (``ClosedLoop._twin_period``) where it
    applies and :func:`available`: a robot that integrates as a unicycle or under the ICR model,
    with no command map, and no speed-profile limits; None: the Python path."""
    from wmrsim.robots.base import Robot
    from wmrsim.robots.skidsteer import SkidSteer

    robot = loop.robot
    integrates = type(robot).integrate in (Robot.integrate, SkidSteer.integrate)
    if (not available() or not integrates or loop._map_command is not None or loop.sim._maps_twist
            or loop.scenario.limits.profile_limited):
        return None
    try:
        return TwinKernel(loop)
    except (ImportError, OSError) as exc:
        warnings.warn(f"wmrsim.compiled: the compiled twin is off ({exc}); set {JIT_ENV}=0 to silence this",
                      RuntimeWarning, stacklevel=2)
        return None


def _remainder(x: float, y: float) -> float:
    """CPython's ``math.remainder(x, y)`` for finite x and y > 0, operation for operation
    (numba has no math.remainder); ``%`` on positive floats is C's fmod."""
    absx = abs(x)
    m = absx % y
    c = y - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:
        r = m - 2.0 * ((0.5 * (absx - m)) % y)
    return math.copysign(1.0, x) * r


def _unicycle(x: float, y: float, theta: float, v: float, omega: float, dt: float) -> tuple[float, float, float]:
    """``kinematics.integrate_unicycle``, the same operations (and ``wrap_angle``)."""
    dtheta = omega * dt
    if abs(dtheta) < 1e-9:
        mid = theta + 0.5 * dtheta
        dx = v * dt * math.cos(mid)
        dy = v * dt * math.sin(mid)
    else:
        radius = v / omega
        dx = radius * (math.sin(theta + dtheta) - math.sin(theta))
        dy = -radius * (math.cos(theta + dtheta) - math.cos(theta))
    wrapped = _remainder_jit(theta + dtheta, 2.0 * math.pi)
    return x + dx, y + dy, (math.pi if wrapped <= -math.pi else wrapped)


def _twin(shaper, pose, i, every, n_steps, dt, x_icr, limited, t_col, x_col, y_col, theta_col, v_col, omega_col,
          v_cmd, omega_cmd, saturated):  # pragma: no cover - compiled
    """One period of ``ClosedLoop._twin_period``; shaper = (v, omega, from v, from omega, target v,
    target omega, step, steps per update, dv_max, dw_max), pose = (x, y, theta), both updated in
    place. Returns (step reached, 1 if the case ended)."""
    v, omega, v0, w0, v1, w1 = shaper[0], shaper[1], shaper[2], shaper[3], shaper[4], shaper[5]
    step, per, dv_max, dw_max = int(shaper[6]), int(shaper[7]), shaper[8], shaper[9]
    x, y, theta = pose[0], pose[1], pose[2]
    done = 0
    for _ in range(every):
        step += 1
        fraction = step / per
        tv, tw = v1, w1
        if fraction < 1.0:
            tv, tw = v0 + fraction * (v1 - v0), w0 + fraction * (w1 - w0)
        dv, dw = tv - v, tw - omega
        scale = max(abs(dv) / dv_max, abs(dw) / dw_max, 1.0)
        v, omega = v + dv / scale, omega + dw / scale
        t_col[i], x_col[i], y_col[i], theta_col[i] = i * dt, x, y, theta
        v_col[i], omega_col[i], v_cmd[i], omega_cmd[i], saturated[i] = v, omega, v, omega, limited
        if i == n_steps:
            done = 1
            break
        if x_icr == 0.0:
            x, y, theta = _unicycle_jit(x, y, theta, v, omega, dt)
        else:  # kinematics.integrate_skid
            qx, qy, qtheta = _unicycle_jit(x + x_icr * math.cos(theta), y + x_icr * math.sin(theta), theta, v, omega, dt)
            x, y, theta = qx - x_icr * math.cos(qtheta), qy - x_icr * math.sin(qtheta), qtheta
        i += 1
    shaper[0], shaper[1], shaper[6] = v, omega, step
    pose[0], pose[1], pose[2] = x, y, theta
    return i, done


_remainder_jit = _unicycle_jit = None  # the compiled helpers, set by _build_twin


def _build_twin() -> Any:
    import numba

    global _remainder_jit, _unicycle_jit
    _remainder_jit = numba.njit(cache=True)(_remainder)
    _unicycle_jit = numba.njit(cache=True)(_unicycle)
    return numba.njit(cache=True)(_twin)


class TwinKernel:
    """The compiled period of one pose-only kinematic twin (:func:`plan_twin`); it writes the
    trajectory's columns in place (inputs and joint rates stay zero, as on the kinematic plant)."""

    def __init__(self, loop: "ClosedLoop") -> None:
        global _twin_kernel
        if _twin_kernel is None:
            _twin_kernel = _build_twin()
        self.period = _twin_kernel
        from wmrsim.robots.skidsteer import SkidSteer

        shaper = loop.shaper
        # the ICR model's offset for the skid-steer (kinematics.integrate_skid), else the unicycle
        self.x_icr = float(loop.robot.params.x_icr) if type(loop.robot).integrate is SkidSteer.integrate else 0.0
        self.state = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, shaper.steps_per_update, shaper._dv_max,
                               shaper._dw_max])
        self.pose = np.zeros(3)

    def apply(self, loop: "ClosedLoop") -> None:
        """The physics steps of one control period from ``loop.step`` (the shaper's target set)."""
        shaper, sim, traj, state, pose = loop.shaper, loop.sim, loop._trajectory, self.state, self.pose
        state[0], state[1] = shaper.v, shaper.omega
        (state[2], state[3]), (state[4], state[5]) = shaper._from, shaper._target
        state[6] = shaper._step
        pose[0], pose[1], pose[2] = sim._pose
        i, done = self.period(state, pose, loop.step, loop.every, loop.n_steps, loop.dt, self.x_icr,
                              shaper.curvature_saturated, traj.t, traj.x, traj.y, traj.theta, traj.v, traj.omega,
                              traj.v_cmd, traj.omega_cmd, traj.saturated)
        shaper.v, shaper.omega, shaper._step = float(state[0]), float(state[1]), int(state[6])
        from wmrsim.kinematics import Pose, Twist

        sim._pose, sim._twist = Pose(*pose.tolist()), Twist(shaper.v, shaper.omega)
        sim.x, sim.y, sim.theta = sim._pose
        sim.v, sim.omega = sim._twist
        loop.step, loop.done = i, bool(done)
