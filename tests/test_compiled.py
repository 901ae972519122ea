"""The compiled kernel (wmrsim.compiled) records what the Python path records, where it applies."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

import wmrsim
from wmrsim.scenario import Integrator
from wmrsim import compiled
from wmrsim.runner import ClosedLoop, simulate

pytest.importorskip("numba", reason="numba is not installed (pip install 'wmrsim[jit]'): the kernel is off")

ARRAYS = ("t", "x", "y", "theta", "v", "omega", "lateral_velocity", "v_cmd", "omega_cmd", "saturated",
          "inputs", "joint_rates", "qpos")


def _scenario(name: str, duration: float = 1.5, **changes):
    return dataclasses.replace(wmrsim.load_scenario(name), duration=duration, **changes)


def _run(monkeypatch, scenario, jit: bool, poke=None, snapshot_at: int | None = None):
    """Drive a ClosedLoop with the scenario's controller; (loop, trajectory, divergence, mid-run copy).

    ``poke(loop)`` runs at each control instant (it may change ``loop.data``)."""
    monkeypatch.setenv(compiled.JIT_ENV, "1" if jit else "0")
    loop = ClosedLoop(scenario, scenario.starts[0])
    snapshot = None
    while not loop.done:
        if poke is not None:
            poke(loop)
        obs = loop.observe()
        if obs is not None:
            loop.apply(loop.controller.command(obs, obs.t))
        if snapshot is None and snapshot_at is not None and loop.step >= snapshot_at:
            snapshot = {k: np.array(getattr(loop.trajectory, k)) for k in ARRAYS}  # what an env reads mid-episode
    traj, diverged = loop.finish()
    return loop, traj, diverged, snapshot


def _assert_same(a, b):
    assert len(a.t) == len(b.t)
    for name in ARRAYS:
        x, y = np.asarray(getattr(a, name), dtype=float), np.asarray(getattr(b, name), dtype=float)
        np.testing.assert_allclose(y, x, rtol=0, atol=1e-12, err_msg=name)
    assert a.extra.keys() == b.extra.keys()


@pytest.mark.parametrize("name", ["parking", "line_tracking", "skid_parking"])
def test_kernel_records_the_python_trajectory(monkeypatch, name):
    scenario = _scenario(name)
    loop, fast, diverged, mid_fast = _run(monkeypatch, scenario, True, snapshot_at=700)
    assert loop._kernel is not None, compiled._why_not(loop)
    _, slow, reference, mid_slow = _run(monkeypatch, scenario, False, snapshot_at=700)
    assert diverged is None and reference is None
    _assert_same(slow, fast)
    for k in ARRAYS:
        np.testing.assert_allclose(mid_fast[k].astype(float), mid_slow[k].astype(float), rtol=0, atol=1e-12)
    assert np.ptp(fast.x) > 0.05 and np.abs(fast.inputs).max() > 0  # it really drove


def _assert_identical(a, b):
    """Every recorded array bit for bit (the kernel runs the same floating-point operations)."""
    assert len(a.t) == len(b.t)
    for name in ARRAYS:
        np.testing.assert_array_equal(np.asarray(getattr(b, name)), np.asarray(getattr(a, name)), err_msg=name)


@pytest.mark.parametrize("name, robot, duration", [
    ("car_line_tracking", "carlike", 1.5),
    ("car_parking", "carlike", 5.0),  # forward, the cusp and the start of the reverse arcs
    ("car_line_tracking", "carlike_servo", 1.5),
])
def test_kernel_records_the_python_trajectory_of_the_car(monkeypatch, name, robot, duration):
    scenario = _scenario(name, duration=duration, robot=robot)
    loop, fast, diverged, mid_fast = _run(monkeypatch, scenario, True, snapshot_at=700)
    assert loop._kernel is not None and loop._kernel.kind == compiled.STEERED, compiled._why_not(loop)
    slow_loop, slow, reference, mid_slow = _run(monkeypatch, scenario, False, snapshot_at=700)
    assert slow_loop._kernel is None and diverged is None and reference is None
    _assert_identical(slow, fast)
    for k in ARRAYS:
        np.testing.assert_array_equal(mid_fast[k], mid_slow[k], err_msg=k)
    # the steering command state handed back by the kernel is the Python path's
    assert loop.robot.command_state() == slow_loop.robot.command_state()
    steer = loop.robot.steer_qpos
    assert np.ptp(fast.qpos[:, steer]) > 0.1  # it really steered (rad)
    assert np.hypot(np.ptp(fast.x), np.ptp(fast.y)) > 0.1 and np.abs(fast.inputs[:, 0]).max() > 0.05  # and drove [m, N m]
    if robot == "carlike_servo":  # the recorded steer input is the servo's torque, not its set point [rad]
        assert 1e-3 < np.abs(fast.inputs[:, 1]).max() <= loop.robot.servo_torque


def _both_paths(monkeypatch, name, overrides, *, duration):
    """The scenario on the kernel and on the Python path, neither diverging, recording the same bit for
    bit; (the kernel's loop, its trajectory, the Python path's loop)."""
    scenario = dataclasses.replace(wmrsim.load_scenario(name, overrides=overrides), duration=duration)
    loop, fast, diverged, _ = _run(monkeypatch, scenario, True)
    assert loop._kernel is not None, compiled._why_not(loop)
    slow_loop, slow, reference, _ = _run(monkeypatch, scenario, False)
    assert slow_loop._kernel is None and diverged is None and reference is None
    _assert_identical(slow, fast)
    return loop, fast, slow_loop


@pytest.mark.parametrize("name, overrides", [
    ("parking_model_error", []),
    ("parking_model_error", ["inner_loop.switching=sign"]),  # the ideal sliding mode: it chatters
    ("parking_model_error", ["inner_loop={type: computed_torque, model_error: {mass: 1.3, wheel_radius: 0.95}}"]),
    ("car_model_error", []),
    ("car_model_error", ["robot=carlike_servo", "inner_loop.model_error={wheelbase: 1.1, mass: 0.8}"]),
    ("parking", ["inner_loop={type: robust_computed_torque}"]),  # the robust term on the true model
])
def test_kernel_records_the_python_trajectory_of_a_model_error(monkeypatch, name, overrides):
    """A model error (its perturbed MjModel stepped forward at the plant's state each update) and the
    robust term, on the kernel: bit for bit the Python path's."""
    loop, fast, _ = _both_paths(monkeypatch, name, overrides, duration=1.5)
    assert loop.inner._sparse.perturbed == (name != "parking")
    assert np.abs(fast.inputs[:, 0]).max() > 0.05  # it drove [N m]


@pytest.mark.parametrize("name, overrides", [
    ("skid_turn_in_place", []), ("skid_turn_in_place_slippery", []),
    ("parking", ["inner_loop={type: pid, k_p: 2.0, k_i: 20.0}", "limits.wheel_torque=0.4"]),  # anti-windup acts
])
def test_kernel_records_the_python_trajectory_of_the_pi_loops(monkeypatch, name, overrides):
    """The wheel-speed PI loops (dynamics.pid.speed_pi, its integral and anti-windup) on the kernel: bit
    for bit the Python path's, the integral handed back included."""
    loop, fast, slow_loop = _both_paths(monkeypatch, name, overrides, duration=2.0)
    np.testing.assert_array_equal(loop.inner._integral, slow_loop.inner._integral)
    assert np.abs(fast.inputs).max() > 0.05 and np.abs(loop.inner._integral).max() > 0
    if "wheel_torque" in str(overrides):
        assert fast.saturated.any()


def test_a_wrong_steering_table_is_refused(monkeypatch):
    monkeypatch.setenv(compiled.JIT_ENV, "1")
    scenario = _scenario("car_line_tracking", duration=0.2)
    loop = ClosedLoop(scenario, scenario.starts[0])
    assert loop._kernel is not None
    F, P, I, rate_dofs = loop.robot.steering_coefficients()
    F = F.copy()
    F[0] = np.nextafter(F[0], 1.0)  # the wheelbase off by one ulp
    monkeypatch.setattr(loop.robot, "steering_coefficients", lambda: (F, P, I, rate_dofs))
    with pytest.warns(RuntimeWarning, match="the steering tables disagree with the robot's sparse_maps"):
        assert compiled.plan(loop) is None


def _push(force):
    def poke(loop):  # a constant external wrench on the base [N, N m] (not a scenario feature: the kernel still runs)
        loop.data.xfrc_applied[loop.robot.base_body_id] = force
    return poke


def _poison(loop):  # at 0.5 s a NaN generalized force: MuJoCo finds an unstable state and resets it
    if loop.step == 500:
        loop.data.qfrc_applied[loop.robot.free_dof] = np.nan


#: which of MuJoCo's checks catches the NaN force depends on the release (measured): 4.0 finds a bad
#: qacc in that step's mj_step2; 4.1 integrates the NaN and finds a bad qpos in the next mj_step1
BAD_STATE = "bad qacc" if tuple(int(p) for p in mujoco.__version__.split(".")[:2]) < (4, 1) else "bad qpos"


@pytest.mark.parametrize("poke, reason", [
    (_push([400.0, 0, 0, 0, 0, 0]), "runaway state"),
    (_push([0, 0, 0, 60.0, 0, 0]), "tipped over"),
    (_poison, f"MuJoCo found an unstable state ({BAD_STATE}) and reset it"),
])
def test_kernel_diverges_like_the_python_path(monkeypatch, poke, reason):
    # implicitfast: MuJoCo's RK4 step lets a NaN applied force pass without effect (measured on 4.1.0),
    # so the poisoned state is the semi-implicit integrator's
    scenario = _scenario("parking", duration=3.0, integrator=Integrator.implicitfast)
    loop, fast, diverged, _ = _run(monkeypatch, scenario, True, poke)
    assert loop._kernel is not None
    _, slow, reference, _ = _run(monkeypatch, scenario, False, poke)
    assert reference is not None and reason in reference.reason
    if poke is _poison:  # either release: the state after step 500 (t = 0.5 s) is the unstable one
        assert (reference.t, reference.steps) == (pytest.approx(0.501), 501)
    assert (diverged.reason, diverged.t, diverged.steps) == (reference.reason, reference.t, reference.steps)
    assert reference.steps % scenario.steps_per_control != 0 or reason.startswith("MuJoCo")  # the kernel found it
    _assert_same(slow, fast)


#: the bundled scenarios the kernel does not cover (their loops run on the Python path): none
PYTHON_PATH: set[str] = set()


@pytest.mark.parametrize("name, overrides", [
    ("parking", ["inner_loop={type: computed_torque, model: analytic}"]),  # the closed form: the array path
    ("car_line_tracking", ["inner_loop={type: pid}", "task.transient=0.1"]),  # the PI loops with a steering PD
])
def test_loops_the_kernel_does_not_cover_run_in_python(monkeypatch, name, overrides):
    monkeypatch.setenv(compiled.JIT_ENV, "1")
    scenario = dataclasses.replace(wmrsim.load_scenario(name, overrides=overrides), duration=0.2)
    loop = ClosedLoop(scenario, scenario.starts[0])
    assert loop._kernel is None and compiled._why_not(loop) is not None


def test_a_car_with_a_speed_profile_limit_runs_in_python(monkeypatch):
    monkeypatch.setenv(compiled.JIT_ENV, "1")
    base = _scenario("car_line_tracking", duration=0.2)
    scenario = dataclasses.replace(base, limits=dataclasses.replace(base.limits, a_brake_max=1.0))
    loop = ClosedLoop(scenario, scenario.starts[0])
    assert loop._kernel is None and compiled._why_not(loop) == "speed-profile limits"


def test_a_wrong_coefficient_table_is_refused(monkeypatch):
    monkeypatch.setenv(compiled.JIT_ENV, "1")
    scenario = _scenario("parking", duration=0.2)
    loop = ClosedLoop(scenario, scenario.starts[0])
    K, rate_dofs = loop.robot.sparse_coefficients()
    K = K.copy()
    K[3, 3] *= 1.0 + 1e-15  # a wheel's -b / r off by one ulp
    monkeypatch.setattr(loop.robot, "sparse_coefficients", lambda: (K, rate_dofs))
    assert compiled._why_not(loop) == "the coefficient table disagrees with sparse_maps"


def test_wmrsim_jit_0_turns_it_off(monkeypatch):
    monkeypatch.setenv(compiled.JIT_ENV, "0")
    scenario = _scenario("parking", duration=0.2)
    assert ClosedLoop(scenario, scenario.starts[0])._kernel is None


def test_an_unusable_numba_falls_back_with_a_warning(monkeypatch):
    monkeypatch.setenv(compiled.JIT_ENV, "1")
    monkeypatch.setattr(compiled, "_kernel", None)

    def broken():
        raise ImportError("numba built for another numpy")

    monkeypatch.setattr(compiled, "_build", broken)
    scenario = _scenario("parking", duration=0.1)
    with pytest.warns(RuntimeWarning, match="numba built for another numpy"):
        loop = ClosedLoop(scenario, scenario.starts[0])
    assert loop._kernel is None
    while not loop.done:  # the Python path runs the case
        obs = loop.observe()
        loop.apply(loop.controller.command(obs, obs.t))
    assert len(loop.trajectory) == 101


@pytest.mark.parametrize("overrides, jit, expected", [
    (["duration=0.02", "task.transient=0.01"], None, False),  # a smoke run: no numba (start-up as WMRSIM_JIT=0)
    (["duration=0.02", "task.transient=0.01", "tyres.model=pacejka"], None, False),  # slip tyres: their law in Python
    (["duration=25.0"], None, True),  # 25 000 steps: the run pays for the load
    (["duration=0.02", "task.transient=0.01"], "1", True),  # WMRSIM_JIT=1: the kernel however short
    ([], "0", False),
])
def test_numba_loads_only_for_a_run_that_pays_for_it(overrides, jit, expected):
    """wmrsim.compiled.worth_loading: numba loads where the run's physics steps reach BREAK_EVEN_STEPS
    (or WMRSIM_JIT=1 asks for it), in a fresh process."""
    code = ("import sys, wmrsim; from wmrsim.runner import ClosedLoop; "
            f"s = wmrsim.load_scenario('car_line_tracking', overrides={overrides}); loop = ClosedLoop(s, s.starts[0]); "
            "print('numba' in sys.modules, loop._kernel is not None)")
    env = {k: v for k, v in os.environ.items() if k != compiled.JIT_ENV}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**env, **({compiled.JIT_ENV: jit} if jit else {})})
    assert out.stdout.split() == [str(expected), str(expected)], out.stderr


def test_the_break_even_counts_every_case_of_the_run(monkeypatch):
    monkeypatch.delenv(compiled.JIT_ENV, raising=False)
    scenario = wmrsim.load_scenario("parking", overrides=["duration=1.0"])  # 8 cases of 1000 steps
    loop = ClosedLoop(scenario, scenario.starts[0])
    assert compiled.scenario_steps(loop.scenario) == loop.n_steps * len(scenario.starts) == 8000
    assert not compiled.worth_loading(compiled.BREAK_EVEN_STEPS - 1) or "numba" in sys.modules
    assert compiled.worth_loading(compiled.BREAK_EVEN_STEPS)


@pytest.mark.parametrize("name", ["parking", "car_line_tracking"])
def test_the_kernels_are_compiled_before_the_loop_runs(name):
    """Building the loop compiles (or loads from numba's cache) the period and the twin's period
    for the very argument types the loop then passes: the loop's first call compiles nothing (a
    compile inside the loop's time made the bench's throughput check read 0.06x on a fresh clone).
    In a fresh process, where no kernel has run yet."""
    code = ("import wmrsim\nfrom wmrsim.runner import ClosedLoop\nfrom wmrsim.scenario import Plant\n"
            f"s = wmrsim.load_scenario({name!r}, overrides=['duration=0.5', 'task.transient=0.1'])\n"
            "loop = ClosedLoop(s, s.starts[0])\n"
            "twin = ClosedLoop(s, s.starts[0], plant=Plant.kinematic, pose_only=True, compiled=loop.model)\n"
            "kernels = (loop._kernel.period, loop._kernel._sense, twin._twin_kernel.period)\n"
            "before = [len(k.signatures) for k in kernels]\nloop.run(), twin.run()\n"
            "print(before, [len(k.signatures) for k in kernels])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
                         env={**os.environ, compiled.JIT_ENV: "1"})
    assert out.stdout.strip() == "[1, 1, 1] [1, 1, 1]", out.stderr


BUNDLED = sorted(p.stem for p in (Path(__file__).resolve().parents[1] / "scenarios").glob("*.yaml"))


@pytest.mark.parametrize("name", BUNDLED)
def test_every_bundled_scenario_records_the_same_with_or_without_the_kernel(monkeypatch, name):
    scenario = _scenario(name, duration=0.6)
    monkeypatch.setenv(compiled.JIT_ENV, "1")
    qualifies = compiled._why_not(ClosedLoop(scenario, scenario.starts[0])) is None
    assert qualifies == (name not in PYTHON_PATH)
    a = simulate(scenario, scenario.starts[-1])
    monkeypatch.setenv(compiled.JIT_ENV, "0")
    b = simulate(scenario, scenario.starts[-1])
    _assert_identical(b[0], a[0])
    assert (a[1] and a[1].reason) == (b[1] and b[1].reason)


@pytest.mark.parametrize("name, overrides", [
    ("parking", []), ("skid_parking", []), ("line_tracking", ["task.transient=0.5"]),
    ("circle_tracking", ["task.transient=0.5"]), ("car_line_tracking", ["task.transient=0.5"]),
    ("car_parking", []), ("car_circle_tracking", ["task.transient=0.5", "robot=carlike_servo"]),
])
def test_compiled_twin_records_what_the_python_twin_records(name: str, overrides: list[str],
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    """The kinematic twin's compiled period (wmrsim.compiled.TwinKernel) writes the same rows as
    ClosedLoop._twin_period, bit for bit (the unicycle and the ICR model, angle wrapping included)."""
    from wmrsim.runner import ClosedLoop
    from wmrsim.scenario import Plant

    scenario = wmrsim.load_scenario(name, overrides=["duration=4.0", *overrides])

    def run(jit: str):
        monkeypatch.setenv("WMRSIM_JIT", jit)
        loop = ClosedLoop(scenario, scenario.starts[0], plant=Plant.kinematic, pose_only=True)
        assert (loop._twin_kernel is not None) == (jit == "1")
        return loop.run()[0]

    compiled, python = run("1"), run("0")
    # (the car's steering state is checked through the path: the twist it moves at is recorded)
    for column in ("t", "x", "y", "theta", "v", "omega", "v_cmd", "omega_cmd", "lateral_velocity", "saturated",
                   "inputs", "joint_rates"):
        np.testing.assert_array_equal(getattr(compiled, column), getattr(python, column), err_msg=column)
    assert np.ptp(python.x) + np.ptp(python.y) > 0.05  # it moved


def test_compiled_remainder_is_cpythons() -> None:
    """The kernel's angle wrap matches math.remainder, halfway cases included."""
    import math

    from wmrsim import compiled

    compiled._build_twin()
    rng = np.random.default_rng(2)
    values = [*rng.uniform(-40.0, 40.0, 2000), math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 0.0, -0.0, 1e-300]
    for x in values:
        assert compiled._remainder_jit(x, 2.0 * math.pi) == math.remainder(x, 2.0 * math.pi)
