"""Optional compiled kernel: one control period of the MuJoCo closed loop in numba.

:class:`wmrsim.runner.ClosedLoop` runs each physics step in Python (``MuJoCoPlant.sense``,
``CommandShaper.advance``, ``ComputedTorque.step_inputs``, ``MuJoCoPlant.actuate``/``advance``).
Where the loop qualifies (:func:`plan`), this module runs the same steps of one control period in
compiled code, in the same floating-point order, calling MuJoCo's C API (``mj_step1``,
``mj_mulM``, ``mj_step2``) from the ``libmujoco`` of the ``mujoco`` wheel:

  friction patches -> step1 (not on the period's first step, which ``observe()`` sensed) -> pose,
  twist, lateral velocity of the free joint -> divergence checks -> first-order hold and rate limit
  of the command -> [a model error's perturbed model stepped forward at the plant's state] ->
  computed torque tau = Bbar^-1 (Mbar u + Vbar nu + Fbar [- Q_f] [+ the robust term]) with
  u = dnu_c/dt + K (nu_c - nu) (Fierro & Lewis 1997; the friction term Q_f of Kozlowski & Pazderski
  2004 for ``computed_torque_friction``; Slotine & Li 1991 for ``robust_computed_torque``), or the
  wheel-speed PI loops of ``pid`` -> input limits -> the drive train -> ctrl -> record (every step,
  or every ``record_period`` with the every-step counts) -> tyres -> step2.

Each of those laws is a plain-float function of the module it belongs to (``limits``, ``plants``,
``dynamics.computed_torque``, ``dynamics.friction_torque``, ``dynamics.pid``, ``robots.carlike``,
``disturbances``, ``tyres``, ``actuators``, ``trajectory``, ``kinematics``), which the Python path
calls and :func:`_build` compiles: this module strings them into a period.

Two kinds of robot: those whose maps S, S_dot nu are affine in cos/sin of the heading, given as a
coefficient table (``Robot.sparse_coefficients``: the differential drive, the skid-steer), and the
steered car (``Robot.steering_coefficients``: ``carlike``, ``carlike_servo``), whose branch adds the
command map (the steering target phi_c with its angle, rate and acceleration limits,
``CarLike.update_command``), the pseudo-velocities (v, phi_dot) with the angle target, the maps in
the steering angle phi (tan phi and the Ackermann polynomials; De Luca, Oriolo & Samson 1998),
Bbar formed every step, and for the position servo the drive torque solved from its own row and
the servo's torque recorded. Both kinds are checked against the robot's Python methods before use.

The Python path stays the reference (tests/test_compiled.py checks that both record the same
trajectories); this is an accelerator. It is used when numba is installed (``pip install
'wmrsim[jit]'``), ``WMRSIM_JIT`` is not ``0`` and the run is long enough to pay for numba's load
(:func:`worth_loading`); numba is imported only then, so a plain install never loads it.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import glob
import importlib.util
import math
import os
import sys
import warnings
from types import SimpleNamespace
from typing import Any

import mujoco
import numpy as np

from wmrsim.plants import RUNAWAY_FACTOR, MuJoCoPlant, unstable_state

#: a ``wmrsim.runner.ClosedLoop``, which plans its kernel here: the runner imports this module, not
#: the other way round
ClosedLoop = Any

#: "0": the Python path even where the kernel applies; "1": the kernel on every run it applies to,
#: however short; unset: where it applies and the run pays for numba's load (:func:`worth_loading`)
JIT_ENV = "WMRSIM_JIT"

# kernel status codes
OK, DONE, NOT_FINITE, TIPPED, RUNAWAY, BAD_INPUTS, RESET, RESET_IN_SENSE = range(8)
# robot kinds: maps affine in cos/sin of the heading (a coefficient table), the steered car
AFFINE, STEERED = range(2)
# indices into the steering ints (``Robot.steering_coefficients``)
_STEER_QPOS, _STEER_DOF, _TERMS, _SERVO = 10, 11, 12, 18

_kernel: Any = None  # the compiled (sense, period), built on first use


@functools.cache
def _numba_installed() -> bool:
    return importlib.util.find_spec("numba") is not None


def available() -> bool:
    """Whether the kernel may be used: numba importable and ``WMRSIM_JIT`` not ``"0"``."""
    return os.environ.get(JIT_ENV, "1") != "0" and _numba_installed()


#: [physics steps] a scenario's run (all its cases) this long pays for loading numba and the kernels
#: from numba's cache, once per process: 0.5 s, or 1.0 s where scipy is installed (numba then imports
#: scipy.linalg for its BLAS as it loads). The break-even measured on parking (loop and twin) lay
#: between 16 000 and 32 000 steps (docs/performance.md, "Start-up"; scripts/startup.py --break-even)
BREAK_EVEN_STEPS = 20_000


def worth_loading(steps: int) -> bool:
    """Whether a run of ``steps`` physics steps should use the compiled kernels: :func:`available`,
    and either numba is loaded in this process already or the run is long enough to pay for its load
    (:data:`BREAK_EVEN_STEPS`). A short run (a smoke test, ``--set duration=0.02``) starts as fast
    as with ``WMRSIM_JIT=0``. ``WMRSIM_JIT=1`` uses them on every run, however short."""
    if not available():
        return False
    return os.environ.get(JIT_ENV) == "1" or "numba" in sys.modules or steps >= BREAK_EVEN_STEPS


def scenario_steps(scenario: Any) -> int:
    """The physics steps of a whole run of ``scenario`` (a ``wmrsim.Scenario``): per case, times its cases."""
    return round(scenario.duration / scenario.timestep) * max(1, len(scenario.starts))


def _why_not(loop: ClosedLoop) -> str | None:
    """Why ``loop`` cannot use the kernel, or None when it can (cheap; imports nothing)."""
    from wmrsim.dynamics.computed_torque import ComputedTorque
    from wmrsim.robots.base import Robot

    # loaded when a scenario names them
    friction, robust = sys.modules.get("wmrsim.dynamics.friction_torque"), sys.modules.get("wmrsim.dynamics.robust")
    kernel_loops = (ComputedTorque, *([friction.FrictionComputedTorque] if friction else []),
                    *([robust.RobustComputedTorque] if robust else []))

    sim, inner, robot = loop.sim, loop.inner, loop.robot
    if type(sim) is not MuJoCoPlant:
        return "not the MuJoCo plant"
    if (sim.motor is not None and sim.motor.lagged) or sim.pushes is not None:
        return "motor lag or pushes"
    if loop.scenario.limits.profile_limited:
        return "speed-profile limits"
    steering = robot.steering_coefficients()
    if loop._map_command is not None and steering is None:
        return "a robot command map without steering tables"
    if _is_pid(inner):
        if steering is not None or robot.sparse_coefficients() is None or not _table_matches(loop):
            return "the PI loops on a robot without a coefficient table"
        return None
    if type(inner) not in kernel_loops:
        return f"inner loop {type(inner).__name__}"
    if inner._sparse is None or inner._theta is not None or loop.model.nu != 2:
        return "not the exact MJCF model with two inputs"
    servo = steering is not None and int(steering[2][_SERVO]) == 1
    if inner._sparse.servo != (1 if servo else -1):
        return "a position-servo input the kernel does not know"
    if (sim._mapped_torques or type(robot).input_torques is not Robot.input_torques) and not servo:
        return "robot maps its recorded torques"
    own = inner._sparse.robot  # the loop's own model's adapter (a model error's perturbed one)
    if steering is not None:
        if (own.steering_coefficients() is None) or not _steering_matches(loop, steering):
            return "the steering tables disagree with the robot's methods"
        return None
    if robot.sparse_coefficients() is None or own.sparse_coefficients() is None:
        return f"robot {robot.name!r} has no coefficient table"
    if not _table_matches(loop):
        return "the coefficient table disagrees with sparse_maps"
    return None


def _is_pid(inner: Any) -> bool:
    """Whether ``inner`` is the wheel-speed PI loop on its scalar path (``SpeedPI._weights``)."""
    pid = sys.modules.get("wmrsim.dynamics.pid")
    return pid is not None and type(inner) is pid.SpeedPI and inner._weights is not None


def _table_matches(loop: ClosedLoop) -> bool:
    """Check the loop's own model's table against its Python maps (``sparse_maps``) and the robot's
    ``rates`` and identity nu at a few states."""
    robot, data = loop.robot, loop.data
    sparse = getattr(loop.inner, "_sparse", None)
    own, own_data = (sparse.robot, sparse.data) if sparse is not None else (robot, data)
    K, _ = own.sparse_coefficients()
    _, rate_dofs = robot.sparse_coefficients()
    if K.shape != (len(robot.map_dofs), 10) or len(rate_dofs) != 2:
        return False
    rng = np.random.default_rng(0)
    qd = rng.normal(size=loop.model.nv).tolist()
    q = data.qpos.tolist()
    for theta, n0, n1 in ((0.3, 0.7, -1.3), (-2.9, -0.2, 2.1), (1.7, 1.1, 0.4)):
        c, s = math.cos(theta), math.sin(theta)
        col0, col1, rate = own.sparse_maps(own_data, q, theta, (n0, n1))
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


def _steering_matches(loop: ClosedLoop, steering: tuple) -> bool:
    """Check what the steering branch takes as given against the robot's Python methods at a few
    states: nu_target, measured_nu, angle_target, the servo's set point and the joint rates. (The
    compiled command map, maps and servo torque are checked when the kernel is built:
    :func:`_steering_mismatch`.)"""
    robot, data = loop.robot, loop.data
    F, P, I, rate_dofs = steering
    if (F.shape != (10,) or P.shape[0] != 6 or I.shape != (19,) or len(rate_dofs) != 2
            or sorted(I[:10].tolist()) != list(range(len(robot.map_dofs))) or max(I[_TERMS:_SERVO]) > P.shape[1]):
        return False
    steer_qpos, steer_dof, servo = int(I[_STEER_QPOS]), int(I[_STEER_DOF]), int(I[_SERVO]) == 1
    rng = np.random.default_rng(0)
    qd = rng.normal(size=loop.model.nv).tolist()
    q = data.qpos.tolist()
    saved = robot.command_state()
    try:
        for phi_c, rate, accel, n0, n1 in ((0.2, -1.1, 30.0, 0.7, -1.3), (-0.4, 3.2, -40.0, -0.2, 2.1)):
            robot.set_command_state(phi_c, rate, accel)
            q[steer_qpos] = phi_c - 0.05
            if (robot.nu_target(n0, n1, 0.5, -0.5) != (n0, rate, 0.5, accel)
                    or robot.measured_nu(data, qd, n0, n1) != (n0, qd[steer_dof])
                    or robot.angle_target(data, q) != (1, phi_c, q[steer_qpos])):
                return False
            index, set_points = robot.servo_inputs()
            if servo and (index.tolist() != [1] or set_points.tolist() != [phi_c]):
                return False
    finally:
        robot.set_command_state(*saved)
    return [_mean(qd, dofs) for dofs in rate_dofs] == robot.rates(qd)


def _steering_mismatch(loop: ClosedLoop, sf: np.ndarray, sp: np.ndarray, si: np.ndarray, msf: np.ndarray,
                       msp: np.ndarray, msi: np.ndarray) -> str | None:
    """The first of the compiled command map, maps and servo torque that differs from the robot's
    own (``update_command``, ``input_torques``; ``sparse_maps`` of the loop's own model, whose tables
    are ``msf``, ``msp``, ``msi``) at a few states, bit for bit; None."""
    robot, data, dt = loop.robot, loop.data, loop.inner_dt
    own, own_data = loop.inner._sparse.robot, loop.inner._sparse.data
    steer_qpos, steer_dof = int(si[_STEER_QPOS]), int(si[_STEER_DOF])
    maps, powers = np.zeros((3, len(robot.map_dofs))), np.zeros(msp.shape[1])
    q = data.qpos.tolist()
    for phi, theta, n0, n1 in ((0.0, 0.3, 0.7, 0.0), (0.31, -2.9, -1.2, 2.3), (-0.419, 1.7, 2.0, -3.1),
                               (0.05, 3.0, -0.01, 0.4)):
        q[steer_qpos] = phi
        expected = [list(column) for column in own.sparse_maps(own_data, q, theta, (n0, n1))]
        _steer_maps_jit(msf, msp, msi, phi, math.cos(theta), math.sin(theta), n0, n1, powers, maps)
        if maps.tolist() != expected:
            return "sparse_maps"
    from wmrsim.kinematics import Twist

    wanted = math.atan(robot.params.L * 0.3 / 1.0)
    saved, state = robot.command_state(), np.zeros(3)
    try:
        for command in ((0.0, 0.0, 0.0, 1.0, 0.3), (0.1, 0.0, 0.0, 0.0005, 2.0), (0.0, 3.2, 0.0, -1.5, 9.0),
                        (wanted - 2e-5, 0.0, 0.0, 1.0, 0.3), (0.3, -2.0, 10.0, 0.8, -2.5), (-0.41, -3.0, 0.0, 0.5, -3.0)):
            robot.set_command_state(*command[:3])
            expected = robot.update_command(Twist(*command[3:]), dt)
            state[:] = command[:3]
            if _steer_command_jit(sf, command[3], command[4], dt, state) != expected or \
                    state.tolist() != list(robot.command_state()):
                return "update_command"
    finally:
        robot.set_command_state(*saved)
    if int(si[_SERVO]) == 1:
        phi, phi_dot = float(data.qpos[steer_qpos]), float(data.qvel[steer_dof])
        try:
            for angle, rate, set_point in ((0.1, -0.5, 0.3), (-0.2, 2.0, 0.41), (0.3, 0.0, -0.419)):
                data.qpos[steer_qpos], data.qvel[steer_dof] = angle, rate
                expected = robot.input_torques(data, np.array([1.5, set_point])).tolist()[1]
                if _servo_torque_jit(sf, set_point, angle, rate) != expected:
                    return "input_torques"
        finally:
            data.qpos[steer_qpos], data.qvel[steer_dof] = phi, phi_dot
    return None


def _mean(qd: list[float], dofs: tuple[int, ...]) -> float:
    """The kernel's joint rate: qvel summed over ``dofs`` in order, divided by their count."""
    total = qd[dofs[0]]
    for k in dofs[1:]:
        total += qd[k]
    return total / len(dofs) if len(dofs) > 1 else total


def _ready(dispatcher: Any, arguments: tuple) -> None:
    """Compile ``dispatcher`` for the types of ``arguments`` now, or load it from numba's cache, so
    that the loop's first call does not (a first compile takes seconds: a case's loop time, which
    the bench's throughput check divides by, must not count it)."""
    if not dispatcher.signatures:
        import numba

        dispatcher.compile(tuple(numba.typeof(a) for a in arguments))


def plan(loop: ClosedLoop) -> "Kernel | None":
    """The kernel for ``loop`` where it qualifies and pays for its load (:func:`worth_loading`); None:
    the Python path."""
    if not worth_loading(scenario_steps(loop.scenario)) or _why_not(loop) is not None:
        return None
    try:
        return Kernel(loop)
    except _Unsupported:
        return None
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
    global _step1, _step2, _step, _mul_m, _sense_jit
    _step1 = types.ExternalFunction("mj_step1", types.void(types.uintp, types.uintp))
    _step2 = types.ExternalFunction("mj_step2", types.void(types.uintp, types.uintp))
    _step = types.ExternalFunction("mj_step", types.void(types.uintp, types.uintp))
    _mul_m = types.ExternalFunction("mj_mulM", types.void(types.uintp, types.uintp, types.uintp, types.uintp))
    global _fwd_position, _fwd_velocity, _robust_jit
    _fwd_position = types.ExternalFunction("mj_fwdPosition", types.void(types.uintp, types.uintp))
    _fwd_velocity = types.ExternalFunction("mj_fwdVelocity", types.void(types.uintp, types.uintp))
    # libm's pow under its _Float64 name (the same function in glibc), which LLVM does not rewrite:
    # pow(x, 2.0) becomes x * x when called as "pow", and CPython's float ** int calls pow itself
    # (glibc >= 2.27; elsewhere the steering branch is off, the affine one still runs)
    try:
        llvm.load_library_permanently(ctypes.util.find_library("m") or "libm.so.6")
    except RuntimeError:
        pass  # libm's symbols are usually in the process already
    global _record_jit
    global _powf64, _ipow_jit, _poly_at_jit, _front_jit, _steer_command_jit, _steer_maps_jit, _servo_torque_jit
    global _steering_available
    _steering_available = bool(llvm.address_of_symbol("powf64"))
    _powf64 = types.ExternalFunction("powf64" if _steering_available else "pow",
                                     types.float64(types.float64, types.float64))
    jit = numba.njit(cache=True)
    global _steering_command_jit, _servo_law_jit, _hold_jit, _rate_limited_jit, _readout_jit
    from wmrsim.limits import first_order_hold, rate_limited
    from wmrsim.plants import free_body_readout
    from wmrsim.robots.carlike import servo_torque, steering_command

    _steering_command_jit, _servo_law_jit = jit(steering_command), jit(servo_torque)
    _hold_jit, _rate_limited_jit, _readout_jit = jit(first_order_hold), jit(rate_limited), jit(free_body_readout)
    _ipow_jit, _poly_at_jit, _front_jit = jit(_ipow), jit(_poly_at), jit(_front)
    _steer_command_jit, _steer_maps_jit, _servo_torque_jit = jit(_steer_command), jit(_steer_maps), jit(_servo_torque)
    _sense_jit = jit(_sense)
    global _accumulate_jit
    from wmrsim.trajectory import accumulate

    _accumulate_jit = jit(accumulate)
    _record_jit = jit(_record)
    global _tyre_jit, _tyre_loads_jit, _band_jit, _feedforward_jit
    from wmrsim.actuators import coulomb_feedforward, torque_speed_band
    from wmrsim.tyres import compiled_loads, compiled_step

    _band_jit, _feedforward_jit = jit(torque_speed_band), jit(coulomb_feedforward)
    global _patch_jit
    from wmrsim.disturbances import patch_friction

    _patch_jit = jit(patch_friction)
    from wmrsim.dynamics.computed_torque import cramer, input_gains, reduced_force, robust_force, robust_parts
    from wmrsim.dynamics.friction_torque import friction_term

    global _reduced_force_jit, _robust_parts_jit, _input_gains_jit, _cramer_jit, _friction_jit
    _robust_jit, _reduced_force_jit, _robust_parts_jit = jit(robust_force), jit(reduced_force), jit(robust_parts)
    _input_gains_jit, _cramer_jit, _friction_jit = jit(input_gains), jit(cramer), jit(friction_term)
    global _pid_jit
    from wmrsim.dynamics.pid import speed_pi

    _pid_jit = jit(speed_pi)

    _tyre_jit, _tyre_loads_jit = compiled_step(), compiled_loads()
    return _sense_jit, jit(_period)


# MuJoCo's C functions, libm's pow and the compiled helpers, set by _build
_step1 = _step2 = _step = _mul_m = _sense_jit = _record_jit = _powf64 = _tyre_jit = _tyre_loads_jit = None
_band_jit = _feedforward_jit = _patch_jit = _fwd_position = _fwd_velocity = _robust_jit = _accumulate_jit = None
_pid_jit = _steering_command_jit = _servo_law_jit = _hold_jit = _rate_limited_jit = _readout_jit = None
_reduced_force_jit = _robust_parts_jit = _input_gains_jit = _cramer_jit = _friction_jit = None
_ipow_jit = _poly_at_jit = _front_jit = _steer_command_jit = _steer_maps_jit = _servo_torque_jit = None
_steering_available = False  # libm's powf64 found (the steering branch's condition)


class _Unsupported(RuntimeError):
    """The kernel cannot run this loop on this platform (the Python path runs it, without a warning)."""


def _ipow(x, n):
    """CPython's ``x ** n`` for a float x and an integer n >= 0 (``float_pow``: its special cases, then libm's pow)."""
    if n == 0.0:
        return 1.0
    if x != x:
        return x
    odd = n % 2.0 == 1.0
    if math.isinf(x):
        return x if odd else abs(x)
    if x == 0.0:
        return x if odd else 0.0
    negate = False
    if x < 0.0:
        x, negate = -x, odd
    if x == 1.0:
        return -1.0 if negate else 1.0
    out = _powf64(x, n)
    return -out if negate else out


def _steer_command(sf, v, omega, dt, state):
    """``robots.carlike.steering_command`` with the car's table ``sf`` (L, ..., the limits, the hold
    speed) on the command state ``state`` (phi_c, its rate, its acceleration; updated): whether limited."""
    state[0], state[1], state[2], limited = _steering_command_jit(sf[0], sf[3], sf[4], sf[5], sf[6], v, omega, dt,
                                                                  state[0], state[1])
    return limited


def _poly_at(sp, si, j, powers):
    """Ackermann polynomial ``j`` of CarLike._knuckle_polys: its terms summed by ascending power."""
    total = 0.0
    for e in range(si[_TERMS + j]):
        total += sp[j, e] * powers[e]
    return total


def _front(sign, ratio, t, sec2, delta, ddelta):
    """One front wheel of CarLike._front_factors_flat: (rolling rate per unit v times r, d/dphi of it)."""
    along = 1.0 + sign * ratio * t
    return (along * math.cos(delta) + t * math.sin(delta),
            (sign * ratio * math.cos(delta) + math.sin(delta)) * sec2
            + (-along * math.sin(delta) + t * math.cos(delta)) * ddelta)


def _steer_maps(sf, sp, si, phi, c, s, n0, n1, powers, maps):
    """CarLike.sparse_maps at steering angle phi [rad], heading cos/sin c, s and nu = (n0, n1):
    S[:, 0], S[:, 1], S_dot nu on the map dofs into the rows of ``maps``."""
    L, b, r = sf[0], sf[1], sf[2]
    x, y, yaw, rear_left, rear_right, front_left, front_right, steer, knuckle_left, knuckle_right = (
        si[0], si[1], si[2], si[3], si[4], si[5], si[6], si[7], si[8], si[9])
    t = math.tan(phi)
    sec2 = 1.0 + _ipow_jit(math.tan(phi), 2.0)
    for k in range(powers.shape[0]):
        powers[k] = _ipow_jit(phi, float(k))
    left0, left1, left2 = _poly_at_jit(sp, si, 0, powers), _poly_at_jit(sp, si, 1, powers), _poly_at_jit(sp, si, 2, powers)
    right0, right1, right2 = _poly_at_jit(sp, si, 3, powers), _poly_at_jit(sp, si, 4, powers), _poly_at_jit(sp, si, 5, powers)
    ratio = b / L
    front_l, dfront_l = _front_jit(-1.0, ratio, t, sec2, left0, left1)
    front_r, dfront_r = _front_jit(1.0, ratio, t, sec2, right0, right1)
    maps[:, :] = 0.0
    maps[0, x], maps[0, y], maps[0, yaw] = c, s, t / L
    maps[0, rear_left], maps[0, rear_right] = (1.0 - b * t / L) / r, (1.0 + b * t / L) / r
    maps[0, front_left], maps[0, front_right] = front_l / r, front_r / r
    maps[1, steer] = 1.0
    maps[1, knuckle_left], maps[1, knuckle_right] = left1, right1
    v, phi_dot = n0, n1
    omega = v * t / L
    maps[2, x], maps[2, y] = -v * omega * s, v * omega * c
    maps[2, yaw] = v * sec2 * phi_dot / L
    rear = b * sec2 * phi_dot * v / (L * r)
    maps[2, rear_left], maps[2, rear_right] = -rear, rear
    maps[2, front_left] = v * phi_dot * dfront_l / r
    maps[2, front_right] = v * phi_dot * dfront_r / r
    maps[2, knuckle_left] = left2 * _ipow_jit(phi_dot, 2.0)
    maps[2, knuckle_right] = right2 * _ipow_jit(phi_dot, 2.0)


def _servo_torque(sf, set_point, phi, phi_dot):
    """``robots.carlike.servo_torque`` with the servo's gains and limit from the car's table ``sf``."""
    return _servo_law_jit(sf[7], sf[8], sf[9], set_point, phi, phi_dot)


def _sense(m, d, ints, fl, qpos, qvel, xmat, clock, out, patches):
    """MuJoCoPlant.sense: the friction patches (``patches``: ``FrictionPatches.tables`` and the
    geom_xpos, geom_friction views; no geoms: none), mj_step1, the readout into ``out`` and the
    divergence checks; a status."""
    a, dd, base = ints[0], ints[1], ints[5]
    if patches[0].shape[0]:
        _patch_jit(patches[0], patches[1], patches[2], patches[3], patches[4], patches[5], patches[6])
    before = clock[0]
    _step1(m, d)
    if clock[0] < before:
        return RESET_IN_SENSE
    px, py, theta, v, omega, lateral = _readout_jit(qpos, qvel, a, dd)
    out[0], out[1], out[2], out[3], out[4], out[5] = px, py, theta, v, omega, lateral
    if not math.isfinite(v + omega + px + py + theta):
        return NOT_FINITE
    if not xmat[base * 9 + 8] >= 0.5:
        return TIPPED
    if abs(v) > fl[3] or abs(omega) > fl[4]:
        return RUNAWAY
    return OK


def _period(m, d, ints, fl, K, dofs, bgain, rdofs, rcount, contacts, sf, sp, si, steer, maps, powers, shaper, qpos,
            qvel, ctrl, bias, passive, xmat, clock, acc, Ma, out, cols, saturated, inputs, rates, qrows, tyres, drive, rmap,
            patches, own, record, i, limited):
    """Physics steps from step ``i`` to the next control instant; (status, step reached, sensed).

    At the next control instant it also senses the state there (``MuJoCoPlant.sense``: mj_step1,
    the readout into ``out``, the checks) for the ``observe()`` that comes next, and returns that
    status as ``sensed``; -1 where the period ended otherwise (the case's end, a divergence).

    ``ints``, ``fl``: the loop's constants (:class:`Kernel`); ``K``: the affine robot's S and S_dot nu
    table on its map dofs ``dofs``; ``bgain``: B on them; ``rdofs``, ``rcount``: the joints whose
    mean rate each input's is; ``contacts``: (J_i flattened, N_i) of the friction term; ``sf``,
    ``sp``, ``si``: the steered robot's tables (``Robot.steering_coefficients``), ``steer``: its
    command state (phi_c, rate, acceleration), updated; ``maps``, ``powers``: scratch; ``shaper``:
    (v_c, omega_c, from, target, step), updated; qpos ... xmat, ``clock`` (mjData.time): views of
    MjData; ``cols``, ``saturated``, ``inputs``, ``rates``, ``qrows``: the trajectory, row i on;
    ``tyres``: the arguments of ``wmrsim.tyres.tyre_step`` but the step, then sensordata (for
    ``tyre_loads`` after each step); no rows: MuJoCo's friction. ``drive``: per input (stall torque,
    1 / no-load speed, Coulomb friction, eps^2) of ``wmrsim.actuators`` (0: none), ``rmap``: each input's
    transmission rate as weights on the map dofs (the friction feed-forward's target rate);
    ``patches``: the friction patches (:func:`_sense`); ``own``: the loop's own model (m, d addresses,
    its qpos and qvel views, its steering tables msf, msp, msi, a scratch row): the plant's, or a model
    error's perturbed copy (``ints[9]``: the plant's state copied in and its forward dynamics run at each
    update), whose M, bias (``bias``, ``passive``) and maps (K, ``bgain``, msf...) the inner loop uses;
    ``ints[10]``: the robust term (0 none, 1 saturated, 2 sign) with delta, eta, phi in ``fl[17:22]``;
    ``ints[11]``: physics steps per recorded row, ``record``: :func:`_record`'s totals; ``ints[12]``:
    the inner loop is ``pid`` (SpeedPI: k_p, k_i, its period in ``fl[22:25]``, its integral in ``own``,
    the per-input rate weights in ``rmap``) rather than the computed torque.
    """
    every, n_steps, friction, kind, inner_every, whole = ints[2], ints[3], ints[4], ints[6], ints[7], ints[8] == 1
    dt, k_v, k_omega, k_position, inner_dt = fl[0], fl[1], fl[2], fl[15], fl[16]
    mu, eps2, k_f, at_command, dv_max, dw_max = fl[5], fl[6], fl[7], fl[8], fl[9], fl[10]
    lo0, hi0, lo1, hi1 = fl[11], fl[12], fl[13], fl[14]
    steer_qpos, steer_dof, servo = si[_STEER_QPOS], si[_STEER_DOF], si[_SERVO] == 1
    perturbed, robust, rec, pid = ints[9] == 1, ints[10], ints[11], ints[12] == 1
    m2, d2, qpos2, qvel2, msf, msp, msi, mu_full, pid_integral = own
    rob = (fl[17], fl[18], fl[19], fl[20], fl[21], robust == 2)
    nmap = dofs.shape[0]
    t = i * dt
    # the last inner-loop update's command, inputs and saturation (every period starts with an update)
    v_c, omega_c, tau0, tau1, held = shaper[0], shaper[1], 0.0, 0.0, False
    for j in range(every):
        # ---- MuJoCoPlant.sense (the first step's state is the one observe() sensed into ``out``)
        if j > 0:
            status = _sense_jit(m, d, ints, fl, qpos, qvel, xmat, clock, out, patches)
            if status != OK:
                return status, i, -1
        px, py, theta, v, omega, lateral = out[0], out[1], out[2], out[3], out[4], out[5]
        if j % inner_every == 0:  # an inner-loop update; between updates the inputs are held (MuJoCoPlant.hold)
            c, s = math.cos(theta), math.sin(theta)
            # ---- CommandShaper.advance (first-order hold, rate limit)
            shaper[6] += 1.0
            v1, w1 = _hold_jit(shaper[2], shaper[3], shaper[4], shaper[5], shaper[6] / (every // inner_every))
            pv, pw = shaper[0], shaper[1]
            v_c, omega_c = _rate_limited_jit(v1, w1, pv, pw, dv_max, dw_max)
            shaper[0], shaper[1] = v_c, omega_c
            dv_c, domega_c = (v_c - pv) / inner_dt, (omega_c - pw) / inner_dt
            # ---- ComputedTorque._sparse_terms: u = dnu_c/dt + K (nu_c - nu), S and S_dot nu on the map dofs
            if perturbed:  # the model's M and bias at the plant's state
                for k in range(qpos.shape[0]):
                    qpos2[k] = qpos[k]
                for k in range(qvel.shape[0]):
                    qvel2[k] = qvel[k]
                _fwd_position(m2, d2)
                _fwd_velocity(m2, d2)
            command_limited = limited
            t1 = omega_c
            if kind == STEERED:
                # CarLike.update_command, then nu_c = (v_c, phi_dot_c + k_position (phi_c - phi)), nu = (v, phi_dot)
                command_limited = _steer_command_jit(sf, v_c, omega_c, inner_dt, steer) or limited
                phi = qpos[steer_qpos]
                n0, n1 = v, qvel[steer_dof]
                t1 = steer[1] + k_position * (steer[0] - phi)
                u0 = dv_c + k_v * (v_c - n0)
                u1 = steer[2] + k_omega * (t1 - n1)
                e0, e1 = v_c - n0, t1 - n1
                _steer_maps_jit(msf, msp, msi, phi, c, s, n0, n1, powers, maps)
            else:  # nu = (v, omega), the command its target
                u0 = dv_c + k_v * (v_c - v)
                u1 = domega_c + k_omega * (omega_c - omega)
                e0, e1 = v_c - v, omega_c - omega
                vw, w2 = v * omega, omega * omega
                for k in range(nmap):
                    maps[0, k] = (K[k, 0] + K[k, 1] * c) + K[k, 2] * s
                    maps[1, k] = (K[k, 3] + K[k, 4] * c) + K[k, 5] * s
                    maps[2, k] = (K[k, 6] * vw * c + K[k, 7] * vw * s) + (K[k, 8] * w2 * c + K[k, 9] * w2 * s)
            if pid:  # SpeedPI: the wheel-speed PI loops on the rates S nu_c asks for (dynamics.pid.speed_pi)
                target0 = target1 = 0.0
                for k in range(nmap):
                    if rmap[0, k] != 0.0:
                        target0 += rmap[0, k] * (maps[0, k] * v_c + maps[1, k] * omega_c)
                for k in range(nmap):
                    if rmap[1, k] != 0.0:
                        target1 += rmap[1, k] * (maps[0, k] * v_c + maps[1, k] * omega_c)
                rate0 = qvel[rdofs[0, 0]]
                for e in range(1, rcount[0]):
                    rate0 += qvel[rdofs[0, e]]
                rate0 = rate0 / rcount[0] if rcount[0] > 1 else rate0
                rate1 = qvel[rdofs[1, 0]]
                for e in range(1, rcount[1]):
                    rate1 += qvel[rdofs[1, e]]
                rate1 = rate1 / rcount[1] if rcount[1] > 1 else rate1
                raw0, raw1 = _pid_jit(fl[22], fl[23], fl[24], pid_integral, target0, target1, rate0, rate1,
                                      lo0, hi0, lo1, hi1)
            else:
                f0 = f1 = 0.0
                if robust == 0:
                    for k in range(nmap):
                        acc[dofs[k]] = maps[0, k] * u0 + maps[1, k] * u1 + maps[2, k]
                    _mul_m(m2, d2, Ma.ctypes.data, acc.ctypes.data)
                    f0, f1 = _reduced_force_jit(maps[0], maps[1], Ma, bias, passive, dofs)
                else:  # RobustComputedTorque: Mbar u and Vbar nu + Fbar apart (computed_torque.robust_force)
                    for k in range(nmap):
                        acc[dofs[k]] = maps[0, k] * u0 + maps[1, k] * u1
                    _mul_m(m2, d2, Ma.ctypes.data, acc.ctypes.data)
                    mu_full[:] = Ma
                    for k in range(nmap):
                        acc[dofs[k]] = maps[2, k]
                    _mul_m(m2, d2, Ma.ctypes.data, acc.ctypes.data)
                    i0, i1, h0, h1 = _robust_parts_jit(maps[0], maps[1], mu_full, Ma, bias, passive, dofs)
                    f0, f1 = _robust_jit(rob, i0, i1, h0, h1, e0, e1)
                b00, b01, b10, b11 = _input_gains_jit(bgain, maps[0], maps[1])  # Bbar = S^T B
                # ---- FrictionComputedTorque: minus the smoothed Coulomb friction Q_f
                if friction:
                    a0, a1 = (v_c, omega_c) if at_command != 0.0 else (v, omega)
                    q0, q1 = _friction_jit(contacts, mu, eps2, a0, a1)
                    f0, f1 = f0 - k_f * q0, f1 - k_f * q1
                # ---- ComputedTorque._solve (Cramer's rule; beside the steering servo, which gets its set
                # point phi_c, the drive torque from its own row), MuJoCoPlant.actuate
                if servo:
                    raw0, raw1 = f0 / b00, steer[0]
                else:
                    raw0, raw1 = _cramer_jit(f0, f1, b00, b01, b10, b11)
                if drive[0, 2] > 0.0 or drive[1, 2] > 0.0:  # ComputedTorque: the transmissions' Coulomb friction
                    t0 = v_c
                    for a in range(2):
                        if drive[a, 2] > 0.0:
                            rate = 0.0
                            for k in range(nmap):
                                if rmap[a, k] != 0.0:
                                    rate += rmap[a, k] * (maps[0, k] * t0 + maps[1, k] * t1)
                            if a == 0:
                                raw0 += _feedforward_jit(drive[a, 2], rate, drive[a, 3])
                            else:
                                raw1 += _feedforward_jit(drive[a, 2], rate, drive[a, 3])
            out[6], out[7] = raw0, raw1
            if not math.isfinite(raw0 + raw1):
                return BAD_INPUTS, i, -1
            tau0 = lo0 if lo0 > raw0 else raw0
            tau0 = hi0 if hi0 < tau0 else tau0
            tau1 = lo1 if lo1 > raw1 else raw1
            tau1 = hi1 if hi1 < tau1 else tau1
            ctrl[0], ctrl[1] = tau0, tau1
            held = command_limited or tau0 != raw0 or tau1 != raw1
        # ---- MuJoCoPlant._deliver: the motors' torque-speed line at this step's rates (MotorModel.apply)
        d0, d1, delivered_saturated = tau0, tau1, held
        if drive[0, 1] > 0.0:
            for a in range(2):
                if drive[a, 0] > 0.0:
                    total = qvel[rdofs[a, 0]]
                    for e in range(1, rcount[a]):
                        total += qvel[rdofs[a, e]]
                    rate = total / rcount[a] if rcount[a] > 1 else total
                    if a == 0:
                        d0 = _band_jit(tau0, rate, drive[a, 0], drive[a, 1])
                    else:
                        d1 = _band_jit(tau1, rate, drive[a, 0], drive[a, 1])
            ctrl[0], ctrl[1] = d0, d1
            delivered_saturated = held or d0 != tau0 or d1 != tau1
        _record_jit(cols, saturated, inputs, rates, qrows, rdofs, rcount, qpos, qvel, sf, i, t, px, py, theta, v, omega,
                    lateral, v_c, omega_c, delivered_saturated, d0, d1, servo, steer_qpos, steer_dof, rec, n_steps, record)
        if i == n_steps:
            return DONE, i, -1
        # ---- MuJoCoPlant.advance: the tyres' slip forces, then the step (RK4 whole: mj_step2 would
        # integrate with Euler)
        if tyres[0].shape[0] > 0:
            _tyre_jit(tyres[0], tyres[1], tyres[2], tyres[3], tyres[4], tyres[5], tyres[6], tyres[7], dt)
        before = clock[0]
        if whole:
            _step(m, d)
        else:
            _step2(m, d)
        if clock[0] < before:
            return RESET, i, -1
        if tyres[0].shape[0] > 0:
            _tyre_loads_jit(tyres[0], tyres[1], tyres[8])
        i += 1
        t = i * dt
    return OK, i, _sense_jit(m, d, ints, fl, qpos, qvel, xmat, clock, out, patches)


def _record(cols, saturated, inputs, rates, qrows, rdofs, rcount, qpos, qvel, sf, i, t, px, py, theta, v, omega,
            lateral, v_c, omega_c, held, tau0, tau1, servo, steer_qpos, steer_dof, rec, n_steps, record):
    """Step ``i``: counted into the totals of a decimated recording (``record``: totals, scratch, the
    transient; ``trajectory.accumulate``), and recorded in its row when it has one (every ``rec``-th step
    and the last; a servo's input as the torque it applies: CarLikeServo.input_torques)."""
    totals, scratch, transient = record
    recorded1 = _servo_torque_jit(sf, tau1, qpos[steer_qpos], qvel[steer_dof]) if servo else tau1
    for r in range(2):
        total = qvel[rdofs[r, 0]]
        for e in range(1, rcount[r]):
            total += qvel[rdofs[r, e]]
        scratch[2 + r] = total / rcount[r] if rcount[r] > 1 else total
    if totals.shape[0]:
        scratch[0], scratch[1] = tau0, recorded1
        _accumulate_jit(totals, t, transient, held, scratch[0:2], scratch[2:4], lateral)
    if i % rec == 0:
        row = i // rec
    elif i == n_steps:
        row = cols.shape[1] - 1
    else:
        return
    cols[0, row], cols[1, row], cols[2, row], cols[3, row], cols[4, row] = t, px, py, theta, v
    cols[5, row], cols[6, row], cols[7, row], cols[8, row] = omega, lateral, v_c, omega_c
    saturated[row] = held
    inputs[row, 0] = tau0
    inputs[row, 1] = recorded1
    rates[row, 0], rates[row, 1] = scratch[2], scratch[3]
    qrows[row, :] = qpos


class Kernel:
    """The compiled period of one :class:`~wmrsim.runner.ClosedLoop` (tables and views resolved once).

    :meth:`apply` stands for the physics steps of ``ClosedLoop.apply`` after ``set_target``. The
    trajectory's base columns become rows of one (9, n) buffer the kernel writes.
    """

    def __init__(self, loop: ClosedLoop) -> None:
        global _kernel
        if _kernel is None:
            _kernel = _build()
        self._sense, self.period = _kernel
        model, data, robot, sim, inner = loop.model, loop.data, loop.robot, loop.sim, loop.inner
        pid = _is_pid(inner)
        # the loop's own model: M, bias, S and B come from it (a model error's copy); the plant for the PI loops
        own = inner._sparse if not pid else SimpleNamespace(
            robot=robot, model=model, data=data, perturbed=False, robust=None, B=[[], []], bias=data.qfrc_bias,
            passive=data.qfrc_passive, feedforward=[(0.0, []), (0.0, [])], eps2=0.0)
        steering = robot.steering_coefficients()
        self.kind = AFFINE if steering is None else STEERED
        nmap = len(robot.map_dofs)
        if steering is None:
            K, rate_dofs = own.robot.sparse_coefficients()[0], robot.sparse_coefficients()[1]
            self.sf, self.sp, self.si = np.zeros(10), np.zeros((6, 1)), np.zeros(19, dtype=np.int64)
            msf, msp, msi = self.sf, self.sp, self.si
        else:
            F, P, I, rate_dofs = steering
            K = np.zeros((nmap, 10))
            self.sf, self.sp = np.ascontiguousarray(F, dtype=float), np.ascontiguousarray(P, dtype=float)
            self.si = np.ascontiguousarray(I, dtype=np.int64)
            mF, mP, mI, _ = own.robot.steering_coefficients()
            msf, msp = np.ascontiguousarray(mF, dtype=float), np.ascontiguousarray(mP, dtype=float)
            msi = np.ascontiguousarray(mI, dtype=np.int64)
            if not _steering_available:
                raise _Unsupported("libm has no powf64 (glibc >= 2.27): the steering branch is off")
            problem = _steering_mismatch(loop, self.sf, self.sp, self.si, msf, msp, msi)
            if problem is not None:
                raise RuntimeError(f"the steering tables disagree with the robot's {problem}")
        self.steer, self.maps, self.powers = np.zeros(3), np.zeros((3, nmap)), np.zeros(max(self.sp.shape[1],
                                                                                             msp.shape[1]))
        self.own = (own.model._address, own.data._address, own.data.qpos, own.data.qvel, msf, msp, msi, np.zeros(model.nv),
                    inner._integral if pid else np.zeros(2))
        self.K = np.ascontiguousarray(K, dtype=float)
        self.dofs = np.array(robot.map_dofs, dtype=np.int64)
        self.bgain = np.zeros((2, len(self.dofs)))
        for a, entries in enumerate(own.B):
            for k, gain in entries:
                self.bgain[a, k] = gain
        width = max(len(r) for r in rate_dofs)
        self.rdofs = np.array([list(r) + [r[0]] * (width - len(r)) for r in rate_dofs], dtype=np.int64)
        self.rcount = np.array([len(r) for r in rate_dofs], dtype=np.int64)
        friction = hasattr(inner, "_contacts")
        self.contacts = np.array(inner._contacts, dtype=float).reshape(-1, 5) if friction else np.zeros((0, 5))
        p = inner.params
        limits = loop.scenario.limits
        self.ints = np.array([sim._free_qpos, sim._free_dof, loop.every, loop.n_steps, int(friction),
                              robot.base_body_id, self.kind, loop.inner_every, int(sim._whole_step),
                              int(own.perturbed), 0 if own.robust is None else 1 + int(own.robust[5]),
                              loop.record_every, int(pid)], dtype=np.int64)
        from wmrsim.dynamics.friction_torque import FrictionAt

        gains = (0.0, 0.0, 0.0) if pid else (p.k_v, p.k_omega, p.k_position)
        self.floats = np.array([
            loop.dt, gains[0], gains[1], sim._runaway[0], sim._runaway[1],
            inner.mu if friction else 0.0, p.slip_velocity ** 2 if friction else 0.0,
            p.friction_scale if friction else 0.0, float(friction and p.friction_at is FrictionAt.command),
            loop.shaper._dv_max, loop.shaper._dw_max, sim.low[0], sim.high[0], sim.low[1], sim.high[1],
            gains[2], loop.inner_dt, *(own.robust[:5] if own.robust is not None else (0.0,) * 5),
            *((p.k_p, p.k_i, inner._dt) if pid else (0.0, 0.0, 0.0))])
        self.m, self.d, self.sim, self.data = model._address, data._address, sim, data
        self.qpos, self.qvel, self.ctrl = data.qpos, data.qvel, data.ctrl
        self.bias, self.passive, self.xmat = own.bias, own.passive, data.xmat.reshape(-1)
        # data.time is a float property: view it in place (mjData keeps ``time`` just before ``energy``)
        self.clock = np.ctypeslib.as_array((ctypes.c_double * 1).from_address(data.energy.ctypes.data - 8))
        now, data.time = data.time, 1234.5678  # check the view with a value it cannot hold by chance
        found = self.clock[0] == 1234.5678
        data.time = now
        if not found:
            raise RuntimeError("cannot locate mjData.time (the layout of mjData changed)")
        self.acc, self.Ma = np.zeros(model.nv), np.zeros(model.nv)
        layer = sim.tyres  # the tyre tables, or none (the same views either way: one compiled signature)
        table, state = (layer.P, layer.S) if layer is not None else (np.zeros((0, 20)), np.zeros((0, 8)))
        self.tyres = (table, state, data.xipos, data.xaxis, data.cvel, data.subtree_com, model.geom_friction,
                      data.xfrc_applied, data.sensordata)
        self.drive = np.zeros((2, 4))  # per input: stall, 1 / w0 (MotorModel), Coulomb friction, eps^2 (feed-forward)
        motor = sim.motor
        if motor is not None:
            self.drive[:, 0], self.drive[:, 1] = motor.stall, motor.inv_w0
        self.rmap = np.zeros((2, nmap))
        # per input: the friction feed-forward's (computed torque), or the PI loops' rate weights
        for a, (friction_a, weights) in enumerate(own.feedforward):
            self.drive[a, 2], self.drive[a, 3] = friction_a, own.eps2
            for k, w in (inner._weights[a] if pid else weights):
                self.rmap[a, k] = w
        self.out = np.zeros(8)
        patches = sim.friction  # the friction patches' tables, or none (the same types either way)
        tables = patches.tables if patches is not None else (np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros((0, 2)),
                                                             np.zeros((0, 2)), np.zeros(0))
        self.patches = (np.ascontiguousarray(tables[0], dtype=np.int64), *(np.ascontiguousarray(t, dtype=float)
                                                                          for t in tables[1:]),
                        data.geom_xpos, model.geom_friction)
        self.shaper = np.zeros(7)
        traj = loop._trajectory
        self.names = ("t", "x", "y", "theta", "v", "omega", "lateral_velocity", "v_cmd", "omega_cmd")  # the kernel's rows
        self.cols = np.zeros((len(self.names), len(traj.t)))
        for k, name in enumerate(self.names):
            setattr(traj, name, self.cols[k])
        self.traj = traj
        self.sensed = -1  # the status of the sensing the last period did at its end (-1: none)
        sim.sense = self.sense  # observe() senses through the kernel too
        #: the period's arguments but the step and the curvature flag (the same arrays all run long)
        self.arguments = (self.m, self.d, self.ints, self.floats, self.K, self.dofs, self.bgain, self.rdofs,
                          self.rcount, self.contacts, self.sf, self.sp, self.si, self.steer, self.maps, self.powers,
                          self.shaper, self.qpos, self.qvel, self.ctrl, self.bias, self.passive, self.xmat,
                          self.clock, self.acc, self.Ma, self.out, self.cols, traj.saturated, traj.inputs,
                          traj.joint_rates, traj.qpos, self.tyres, self.drive, self.rmap, self.patches, self.own,
                          (traj.totals if traj.totals is not None else np.zeros(0), np.zeros(4), loop.transient))
        _ready(self.period, (*self.arguments, 0, False))
        _ready(self._sense, (self.m, self.d, self.ints, self.floats, self.qpos, self.qvel, self.xmat, self.clock, self.out,
                             self.patches))

    def sense(self) -> str | None:
        """``MuJoCoPlant.sense`` compiled: step1, the plant's x, y, theta, v, omega, lateral; the divergence reason or None."""
        status, self.sensed = self.sensed, -1
        if status < 0:  # not sensed by the last period (at the first control instant); else apply() read ``out``
            status = self._sense(self.m, self.d, self.ints, self.floats, self.qpos, self.qvel, self.xmat, self.clock,
                                 self.out, self.patches)
            sim = self.sim
            sim.x, sim.y, sim.theta, sim.v, sim.omega, sim.lateral = self.out[:6].tolist()
        return None if status == OK else self.reason(status, None)

    def apply(self, loop: ClosedLoop) -> None:
        """Run the physics steps of one control period from ``loop.step`` (the shaper's target set)."""
        shaper, state, sim, i = loop.shaper, self.shaper, loop.sim, loop.step
        state[0], state[1] = shaper.v, shaper.omega
        (state[2], state[3]), (state[4], state[5]) = shaper._from, shaper._target
        state[6] = shaper._step
        steered, steer = self.kind == STEERED, self.steer
        if steered:  # the car's command map state goes in and comes back (observe, the twin and env read it)
            steer[0], steer[1], steer[2] = loop.robot.command_state()
        status, j, self.sensed = self.period(*self.arguments, i, shaper.curvature_saturated)
        if loop._estimate is not None:  # the odometry estimate of this control instant, held over the period
            loop._estimate[loop.rows_through(i, j)] = loop.odometer.pose
        shaper.v, shaper.omega, shaper._step = float(state[0]), float(state[1]), int(state[6])
        if steered:
            loop.robot.set_command_state(*steer.tolist())
        out = self.out.tolist()
        sim.x, sim.y, sim.theta, sim.v, sim.omega, sim.lateral = out[:6]
        if status == OK:
            loop.step = j
        elif status == DONE:
            loop.step, loop.done = j, True
        else:
            loop._diverge(self.reason(status, loop), j * loop.dt + loop.dt if status == RESET else j * loop.dt,
                          j + 1 if status == RESET else j)

    def reason(self, status: int, loop: ClosedLoop | None) -> str:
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
        return unstable_state(self.data)  # RESET (in step2), RESET_IN_SENSE (in step1)


# ---------------------------------------------------------------------------------------------
# the kinematic twin: one control period of the pose-only kinematic plant


_twin_kernel: Any = None  # the compiled twin period, built on first use


def plan_twin(loop: ClosedLoop) -> "TwinKernel | None":
    """The compiled period of the pose-only kinematic twin (``ClosedLoop._twin_period``) where it
    applies and :func:`available`: a robot that integrates as a unicycle or under the ICR model,
    with no command map or the car's (``CarLike.update_command``, moving at v tan(phi_c) / L), and
    no speed-profile limits, and that pays for its load (:func:`worth_loading`); None: the Python path."""
    if not worth_loading(scenario_steps(loop.scenario)):
        return None
    from wmrsim.robots.base import Robot
    from wmrsim.robots.carlike import CarLike
    from wmrsim.robots.skidsteer import SkidSteer

    robot = loop.robot
    integrates = type(robot).integrate in (Robot.integrate, SkidSteer.integrate)
    car = isinstance(robot, CarLike) and type(robot).update_command is CarLike.update_command \
        and type(robot).kinematic_twist is CarLike.kinematic_twist
    mapped = loop._map_command is not None or loop.sim._maps_twist
    if not integrates or (mapped and not car) or loop.scenario.limits.profile_limited:
        return None
    try:
        return TwinKernel(loop, car=car)
    except _Unsupported:
        return None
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


def _twin(shaper, pose, i, every, n_steps, dt, inner_every, inner_dt, x_icr, limited, t_col, x_col, y_col, theta_col,
          v_col, omega_col, v_cmd, omega_cmd, saturated, car, sf, steer, rec):  # pragma: no cover - compiled
    """One period of ``ClosedLoop._twin_period``; shaper = (v, omega, from v, from omega, target v,
    target omega, step, steps per update, dv_max, dw_max), pose = (x, y, theta, then out: the last
    step's turn rate, the twist's integral over the period), both updated in place. ``car``: the car's
    command map (:func:`_steer_command` with its table ``sf`` and state ``steer``, updated) and its
    kinematic twist (v, v tan(phi_c) / L). Rows every ``rec`` steps and the last. Returns (step
    reached, 1 if the case ended)."""
    v, omega, v0, w0, v1, w1 = shaper[0], shaper[1], shaper[2], shaper[3], shaper[4], shaper[5]
    step, per, dv_max, dw_max = int(shaper[6]), int(shaper[7]), shaper[8], shaper[9]
    x, y, theta = pose[0], pose[1], pose[2]
    done = 0
    moving, held = omega, limited
    moved_v = moved_omega = 0.0
    for j in range(every):
        if j % inner_every == 0:  # an inner-loop update; the twist is held in between
            step += 1
            tv, tw = _hold_jit(v0, w0, v1, w1, step / per)
            v, omega = _rate_limited_jit(tv, tw, v, omega, dv_max, dw_max)
            moving, held = omega, limited
            if car:  # CarLike.update_command, then CarLike.kinematic_twist
                if _steer_command_jit(sf, v, omega, inner_dt, steer):
                    held = True
                moving = v * math.tan(steer[0]) / sf[0]
        row = i // rec if i % rec == 0 else (t_col.shape[0] - 1 if i == n_steps else -1)
        if row >= 0:
            t_col[row], x_col[row], y_col[row], theta_col[row] = i * dt, x, y, theta
            v_col[row], omega_col[row], v_cmd[row], omega_cmd[row], saturated[row] = v, moving, v, omega, held
        if i == n_steps:
            done = 1
            break
        if x_icr == 0.0:
            x, y, theta = _unicycle_jit(x, y, theta, v, moving, dt)
        else:  # kinematics.integrate_skid
            qx, qy, qtheta = _unicycle_jit(x + x_icr * math.cos(theta), y + x_icr * math.sin(theta), theta, v, moving, dt)
            x, y, theta = qx - x_icr * math.cos(qtheta), qy - x_icr * math.sin(qtheta), qtheta
        moved_v += v * dt
        moved_omega += moving * dt
        i += 1
    shaper[0], shaper[1], shaper[6] = v, omega, step
    pose[0], pose[1], pose[2], pose[3], pose[4], pose[5] = x, y, theta, moving, moved_v, moved_omega
    return i, done


_remainder_jit = _unicycle_jit = None  # the compiled helpers, set by _build_twin


def _build_twin() -> Any:
    import numba

    from wmrsim.kinematics import unicycle_law

    global _remainder_jit, _unicycle_jit
    _remainder_jit = numba.njit(cache=True)(_remainder)
    _unicycle_jit = numba.njit(cache=True)(unicycle_law(_remainder_jit))
    return numba.njit(cache=True)(_twin)


class TwinKernel:
    """The compiled period of one pose-only kinematic twin (:func:`plan_twin`); it writes the
    trajectory's columns in place (inputs and joint rates stay zero, as on the kinematic plant)."""

    def __init__(self, loop: ClosedLoop, *, car: bool = False) -> None:
        global _kernel, _twin_kernel
        if _kernel is None:
            _kernel = _build()  # the car's command map (_steer_command) is the period kernel's
        if car and not _steering_available:
            raise _Unsupported("libm has no powf64: the steering branch is off")
        if _twin_kernel is None:
            _twin_kernel = _build_twin()
        self.period = _twin_kernel
        from wmrsim.robots.skidsteer import SkidSteer

        self.car, self.robot = car, loop.robot
        self.sf = np.ascontiguousarray(loop.robot.steering_coefficients()[0], dtype=float) if car else np.zeros(10)
        self.steer = np.zeros(3)

        shaper = loop.shaper
        # the ICR model's offset for the skid-steer (kinematics.integrate_skid), else the unicycle
        self.x_icr = float(loop.robot.params.x_icr) if type(loop.robot).integrate is SkidSteer.integrate else 0.0
        self.state = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, shaper.steps_per_update, shaper._dv_max,
                               shaper._dw_max])
        self.pose = np.zeros(6)
        traj = loop._trajectory
        _ready(self.period, (self.state, self.pose, 0, loop.every, loop.n_steps, loop.dt, loop.inner_every,
                             loop.inner_dt, self.x_icr, False, traj.t,
                             traj.x, traj.y, traj.theta, traj.v, traj.omega, traj.v_cmd, traj.omega_cmd, traj.saturated,
                             self.car, self.sf, self.steer, loop.record_every))

    def apply(self, loop: ClosedLoop) -> None:
        """The physics steps of one control period from ``loop.step`` (the shaper's target set)."""
        shaper, sim, traj, state, pose = loop.shaper, loop.sim, loop._trajectory, self.state, self.pose
        state[0], state[1] = shaper.v, shaper.omega
        (state[2], state[3]), (state[4], state[5]) = shaper._from, shaper._target
        state[6] = shaper._step
        pose[0], pose[1], pose[2] = sim._pose
        if self.car:
            self.steer[:] = self.robot.command_state()
        i, done = self.period(state, pose, loop.step, loop.every, loop.n_steps, loop.dt, loop.inner_every,
                              loop.inner_dt, self.x_icr,
                              shaper.curvature_saturated, traj.t, traj.x, traj.y, traj.theta, traj.v, traj.omega,
                              traj.v_cmd, traj.omega_cmd, traj.saturated, self.car, self.sf, self.steer,
                              loop.record_every)
        shaper.v, shaper.omega, shaper._step = float(state[0]), float(state[1]), int(state[6])
        from wmrsim.kinematics import Pose, Twist

        if self.car:
            self.robot.set_command_state(*self.steer.tolist())
        x, y, theta, moving, moved_v, moved_omega = pose.tolist()
        if loop._twin_encoders:  # ClosedLoop._twin_period's sums, in its order
            loop.move_wheels(Pose(x, y, theta), moved_v, moved_omega)
        sim._pose, sim._twist = Pose(x, y, theta), Twist(shaper.v, moving)
        sim.x, sim.y, sim.theta = sim._pose
        sim.v, sim.omega = sim._twist
        loop.step, loop.done = i, bool(done)
