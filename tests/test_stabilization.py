"""Time-varying point stabilization (Samson; M'Closkey & Murray): convergence rates, not just convergence."""

import math

import numpy as np
import pytest

import wmrsim
from wmrsim.controllers.base import ControllerContext, Observation
from wmrsim.controllers.stabilization import SamsonParams, SamsonTimeVarying, homogeneous_norm
from wmrsim.kinematics import Pose, Twist, integrate_unicycle, pose_error_in_robot_frame
from wmrsim.limits import CommandLimits
from wmrsim.runner import simulate
from wmrsim.scenario import Plant

GOAL = Pose(0.0, 0.0, 0.0)


def kinematic_run(name: str, start: list[float], *overrides: str):
    """One case of a bundled scenario on the kinematic plant, with a coarse (exact) 10 ms step."""
    scenario = wmrsim.load_scenario(
        name, overrides=["plant=kinematic", "timestep=0.01", "control_period=0.01", f"start={start}", *overrides]
    )
    traj, diverged = simulate(scenario, scenario.starts[0], plant=Plant.kinematic)
    assert diverged is None
    return traj


def fitted_rate(t: np.ndarray, values: np.ndarray) -> tuple[float, float]:
    """Least-squares decay rate of log(values) over t, and the fit's R^2."""
    logs = np.log(values)
    slope, offset = np.polyfit(t, logs, 1)
    residual = logs - (slope * t + offset)
    return -slope, 1.0 - residual.var() / logs.var()


def chained_form_reference_rate(rate: float, *, duration: float, window: tuple[float, float]) -> float:
    """Slow reference: RK4 (5 ms) of the continuous closed loop z' = (u1, u2, z1 u2), eqs. 52-54."""

    def field(t: float, z: np.ndarray) -> np.ndarray:
        z1, z2, z3 = z
        rho = (z1**4 + z2**4 + z3**2) ** 0.25
        u1 = rate * (-z1 + z3 / rho * math.cos(rate * t))
        u2 = rate * (-z2 - z3**2 / rho**3 * math.sin(rate * t))
        return np.array([u1, u2, z1 * u2])

    h, z, ts, rhos = 5e-3, np.array([0.0, 0.0, 0.5]), [], []
    for i in range(round(duration / h)):
        t = i * h
        k1 = field(t, z)
        k2 = field(t + h / 2, z + h / 2 * k1)
        k3 = field(t + h / 2, z + h / 2 * k2)
        k4 = field(t + h, z + h * k3)
        z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        ts.append(t + h)
        rhos.append((z[0] ** 4 + z[1] ** 4 + z[2] ** 2) ** 0.25)
    ts, rhos = np.array(ts), np.array(rhos)
    mask = (ts >= window[0]) & (ts <= window[1])
    return fitted_rate(ts[mask], rhos[mask])[0]


@pytest.mark.parametrize("rate, window", [(1.0, (20.0, 60.0)), (2.0, (10.0, 30.0))])
def test_chained_form_converges_exponentially_at_the_design_rate(rate, window):
    """rho = (z1^4 + z2^4 + z3^2)^(1/4) decays as exp(-gamma t), gamma = rate * gamma_seed.

    gamma_seed comes from the slow reference integration of the law on the unit chained
    form; the robot run (sampled at 10 ms, through the command limits) must show the same rate.
    """
    traj = kinematic_run("parking_chained_form", [0.0, 0.5, 0.0], f"controller.rate={rate}", f"duration={window[1]}")
    rho = np.array([homogeneous_norm(Pose(x, y, th), GOAL) for x, y, th in zip(traj.x, traj.y, traj.theta)])
    mask = (traj.t >= window[0]) & (traj.t <= window[1])
    gamma, r2 = fitted_rate(traj.t[mask], rho[mask])
    design = chained_form_reference_rate(rate, duration=window[1], window=window)
    assert r2 > 0.99, f"log(rho) is not linear in t (R^2 = {r2:.4f}): not exponential"
    assert gamma == pytest.approx(design, rel=0.03)
    assert gamma == pytest.approx(0.119 * rate, rel=0.05)




@pytest.mark.parametrize("start", [[0.0, 0.5, 0.0], [-0.6, 0.3, 0.5], [0.5, -0.4, -0.8]])
def test_samson_lyapunov_function_never_increases(start):
    """V = (e1^2 + e2^2)/2 + e3^2/(2 k2) has V' = -k1 e1^2 - (k3/k2) e3^2 under eq. 49.

    Checks the signs of eq. 49 as re-derived in the docstring, on the exact kinematic plant
    (commands held 1 ms, no limits), with the virtual cart's x_r as the controller keeps it.
    """
    params = SamsonParams()
    controller = SamsonTimeVarying(params)
    pose = Pose(*start)
    controller.reset(ControllerContext(limits=CommandLimits(v_max=1e3, omega_max=1e3), start=pose, goal=GOAL))
    h, values = 1e-3, []
    for i in range(8000):
        t = i * h
        twist = controller.command(Observation(t=t, pose=pose, twist=Twist(0.0, 0.0), goal=GOAL), t)
        e1, e2, e3 = pose_error_in_robot_frame(pose, Pose(controller.x_r, 0.0, 0.0))
        values.append((e1**2 + e2**2) / 2 + e3**2 / (2 * params.k2))
        pose = integrate_unicycle(pose, twist.v, twist.omega, h)
    values = np.array(values)
    assert np.max(np.diff(values)) <= 1e-12
    assert values[-1] < 0.01 * values[0]


@pytest.mark.parametrize("power", [1.0, 2.0])
def test_samson_sideways_error_decays_as_a_power_of_t(power):
    """Averaging (docstring): e2^(-2p) = e2(0)^(-2p) + K t, so e2 ~ t^(-1/(2p)), not exp(-t).

    K = p k2 k_g^2 k3 W^2 / ((k3^2 + W^2)(k5^2 + W^2)); p = 2 gives t^(-1/4), p = 1 the
    t^(-1/2) bound of smooth time-periodic laws. A pure sideways start, 200 s on the kinematic plant.
    """
    k1, k2, k3, k5, kg, w = 1.0, 2.0, 1.0, 1.0, 1.0, 1.0
    traj = kinematic_run(
        "parking_samson", [0.0, 0.3, 0.0], "duration=200",
        f"controller.k1={k1}", f"controller.k2={k2}", f"controller.k3={k3}", f"controller.k5={k5}",
        f"controller.excitation_gain={kg}", f"controller.excitation_frequency={w}",
        f"controller.excitation_power={power}",
    )
    late = traj.t >= 50.0
    t, inverse = traj.t[late], np.abs(traj.y[late]) ** (-2.0 * power)
    K, offset = np.polyfit(t, inverse, 1)
    residual = inverse - (K * t + offset)
    assert 1.0 - residual.var() / inverse.var() > 0.999, "e2^(-2p) is not linear in t"
    predicted = power * k2 * kg**2 * k3 * w**2 / ((k3**2 + w**2) * (k5**2 + w**2))
    assert K == pytest.approx(predicted, rel=0.12)
    # not exponential: the local decay rate of log|e2| keeps falling (~1/t)
    early = (traj.t > 20) & (traj.t < 60)
    rate_early = fitted_rate(traj.t[early], np.abs(traj.y[early]))[0]
    rate_late = fitted_rate(traj.t[traj.t > 150], np.abs(traj.y[traj.t > 150]))[0]
    assert rate_late < 0.6 * rate_early


def test_chained_form_beats_samson_from_the_same_start():
    """The two bundled scenarios' laws from one start after 20 s: exponential vs power law."""
    chained = kinematic_run("parking_chained_form", [0.0, 0.5, 0.0])
    samson = kinematic_run("parking_samson", [0.0, 0.5, 0.0])
    distance = lambda traj: float(np.hypot(traj.x[-1], traj.y[-1]))  # noqa: E731
    assert distance(chained) < 0.002
    assert distance(samson) > 2 * distance(chained)


def test_samson_conditions():
    assert SamsonParams().violated_conditions() == []
    broken = SamsonParams(k2=-1.0, excitation_gain=0.0).violated_conditions()
    assert any("k2 > 0" in b for b in broken) and any("Brockett" in b for b in broken)


def test_bad_gains_are_refused_with_the_condition():
    with pytest.raises(wmrsim.ScenarioError, match="k5 > 0"):
        wmrsim.load_scenario("parking_samson", overrides=["controller.k5=-0.5"])
