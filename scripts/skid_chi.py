"""Measure the skid-steer's ICR track expansion factor chi on MuJoCo, and its turning-in-place torque.

For each floor friction mu the robot (``models/skidsteer.xml``) is driven with a per-side wheel-speed
PI to constant side rates: opposite rates (a turn in place) and the rates of arcs of radius R at
speed v under the differential-drive model. After the transient, chi = r (wR - wL) / (2 b omega)
with the measured yaw rate omega (Martinez et al. 2005; Mandow et al. 2007), and x_ICR = -v_y / omega
from P's measured lateral velocity. The turn in place also gives the mean side torque, against the
isotropic Coulomb prediction 2 r mu N a / sqrt(a^2 + b^2) per side (N = m g / 4 per wheel, a the half
wheelbase, b the half track; docs/skidsteer.md) and against chi_Coulomb = 1 + (a / b)^2.

    MUJOCO_GL=egl python scripts/skid_chi.py            # the table (about 1 min)
    MUJOCO_GL=egl python scripts/skid_chi.py --quick    # two frictions, the turn in place only
    MUJOCO_GL=egl python scripts/skid_chi.py --tyres linear   # on slip tyres (docs/tyres.md): chi
                                                              # against the radius and the speed
"""

from __future__ import annotations

import argparse
import math

import mujoco
import numpy as np

from wmrsim.kinematics import Pose
from wmrsim.robots.skidsteer import GRAVITY, SkidSteerDiffDriveModel
from wmrsim.disturbances import Surface
from wmrsim.tyres import TyreLayer, TyreSpec, resolve
from wmrsim.world import build_world


def measure(mu: float, w_left: float, w_right: float, *, duration: float = 4.0, settle: float = 2.0,
            k_p: float = 4.0, k_i: float = 40.0, tyres: str | None = None) -> dict[str, float]:
    """Drive the side rates (w_left, w_right) [rad/s] on a floor of friction mu; means after ``settle`` [s].
    ``tyres``: a slip model (``wmrsim.tyres``) in place of MuJoCo's contact friction, or None.

    Returns chi, x_icr [m], omega [rad/s], v [m/s], the lateral velocity of P [m/s], the side rates
    [rad/s], the mean |side torque| [N m] and the largest one; on tyres also each tyre's mean normal
    load [N] (``Robot.tyres`` order).
    """
    robot = SkidSteerDiffDriveModel()  # chi = 1: its params are the geometry alone
    spec = None if tyres is None else resolve(TyreSpec(model=tyres), robot.tyre_defaults)
    world = build_world(robot, Pose(0.0, 0.0, 0.0), timestep=0.001, surface=Surface(friction=mu), tyres=spec)
    model, data = world.model, world.data
    layer = TyreLayer(model, data, robot, spec) if spec is not None and spec.slip else None
    target = np.array([w_left, w_right])
    integral = np.zeros(2)
    low, high = robot.input_limits[:, 0], robot.input_limits[:, 1]
    rows, loads = [], []
    n = round(duration / model.opt.timestep)
    for i in range(n):
        mujoco.mj_step1(model, data)
        error = target - robot.actuator_rates(data.qvel)
        raw = k_p * error + k_i * integral
        tau = np.clip(raw, low, high)
        integral += np.where(tau == raw, error * model.opt.timestep, 0.0)
        data.ctrl[:] = tau
        if i * model.opt.timestep >= settle:
            v, lateral, omega = robot.body_velocity(data)
            rows.append((v, lateral, omega, *robot.actuator_rates(data.qvel), *np.abs(tau)))
            if layer is not None:
                loads.append(layer.forces[:, 2])
        if layer is not None:
            layer.step(model.opt.timestep)
        mujoco.mj_step2(model, data)
        if layer is not None:
            layer.read_loads()
    v, lateral, omega, wl, wr, tl, tr = np.mean(rows, axis=0)
    p = robot.params
    return {
        "chi": p.r * (wr - wl) / (2.0 * p.b * omega),
        "x_icr": -lateral / omega,
        "omega": omega,
        "v": v,
        "lateral": lateral,
        "rates": (wl, wr),
        "torque": 0.5 * (tl + tr),
        "peak_torque": float(np.max(np.asarray(rows)[:, 5:])),
        "loads": np.mean(loads, axis=0) if loads else None,
    }


def coulomb_prediction(mu: float) -> tuple[float, float]:
    """(chi, side torque [N m]) of a turn in place under isotropic Coulomb friction, static loads."""
    p = SkidSteerDiffDriveModel()
    world = build_world(p, Pose(0.0, 0.0, 0.0), timestep=0.001)
    q = world.robot.params
    N = q.m * GRAVITY / 4.0
    return 1.0 + (q.a / q.b) ** 2, 2.0 * q.r * mu * N * q.a / math.hypot(q.a, q.b)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="mu 0.3 and 1.0, turn in place only")
    parser.add_argument("--tyres", choices=("linear", "pacejka"), help="slip tyres: chi against radius and speed")
    args = parser.parse_args()
    if args.tyres:
        return tyre_table(args.tyres)
    mus = (0.3, 1.0) if args.quick else (0.2, 0.3, 0.5, 0.7, 1.0)
    robot = SkidSteerDiffDriveModel()
    q = build_world(robot, Pose(0.0, 0.0, 0.0), timestep=0.001).robot.params
    # turn in place: side rates of 1.5 rad/s under the differential-drive model
    spin = 1.5 * q.b / q.r
    # arcs: v = 0.3 m/s on R = 1 m and 0.5 m under the differential-drive model
    arcs = [] if args.quick else [(0.3, 1.0), (0.3, 0.5)]
    print(f"{'mu':>5} {'motion':>22} {'chi':>6} {'x_ICR [m]':>9} {'omega':>7} {'side torque':>11} "
          f"{'Coulomb chi':>11} {'Coulomb torque':>14}")
    for mu in mus:
        chi_c, torque_c = coulomb_prediction(mu)
        m = measure(mu, -spin, spin)
        print(f"{mu:5.2f} {'turn in place 1.5 rad/s':>22} {m['chi']:6.3f} {m['x_icr']:9.4f} {m['omega']:7.3f} "
              f"{m['torque']:11.3f} {chi_c:11.3f} {torque_c:14.3f}")
        for v, radius in arcs:
            omega = v / radius
            m = measure(mu, (v - q.b * omega) / q.r, (v + q.b * omega) / q.r)
            print(f"{mu:5.2f} {f'arc R={radius:g} m v={v:g} m/s':>22} {m['chi']:6.3f} {m['x_icr']:9.4f} "
                  f"{m['omega']:7.3f} {m['torque']:11.3f}")


def tyre_table(model: str) -> None:
    """chi on slip tyres (mu 1) for a turn in place and arcs of radius R at speed v, beside Coulomb friction's."""
    robot = SkidSteerDiffDriveModel()
    q = build_world(robot, Pose(0.0, 0.0, 0.0), timestep=0.001).robot.params
    print(f"skid-steer chi on {model} tyres (mu 1) and on MuJoCo's friction; chi_Coulomb = 1 + (a/b)^2 = "
          f"{1.0 + (q.a / q.b) ** 2:.3f}")
    print(f"{'motion':>26} {'chi ' + model:>12} {'chi coulomb':>12} {'x_ICR [m]':>10}")
    spin = 1.5 * q.b / q.r
    motions = [("turn in place 1.5 rad/s", -spin, spin)]
    for v in (0.3, 0.6, 1.0):
        for radius in (0.5, 1.0, 2.0):
            omega = v / radius
            motions.append((f"arc R={radius:g} m v={v:g} m/s", (v - q.b * omega) / q.r, (v + q.b * omega) / q.r))
    for name, wl, wr in motions:
        m, c = measure(1.0, wl, wr, tyres=model), measure(1.0, wl, wr)
        print(f"{name:>26} {m['chi']:12.3f} {c['chi']:12.3f} {m['x_icr']:10.4f}", flush=True)


if __name__ == "__main__":
    main()
