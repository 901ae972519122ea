"""The MuJoCo car against the kinematic car on car_circle_tracking at 1, 2 and 3 m/s (README table).

Prints, per speed: kinematic_deviation [m], max_lateral_slip [m/s], the largest sideslip angle of P
after the transient beta = atan(v_lateral / v) [deg], rms cross-track error [m], lateral acceleration
v^2 / R [m/s^2]. Usage: python scripts/car_fidelity.py [SPEED ...] [--set KEY=VALUE ...]
(e.g. --set tyres.model=coulomb: MuJoCo's friction in place of the car's slip tyres)
"""

from __future__ import annotations

import math
import sys

import numpy as np

import wmrsim
from wmrsim.runner import run_case


def main(speeds: list[float], overrides: list[str] = ()) -> None:
    print("| v [m/s] | v^2/R [m/s^2] | kinematic_deviation [m] | max_lateral_slip [m/s] | sideslip [deg] "
          "| rms_cross_track_error [m] |")
    print("|---|---|---|---|---|---|")
    for v in speeds:
        # the scenario's reference: from rest at 1 m/s^2 to v, a move that would end at 40 s
        scenario = wmrsim.load_scenario("car_circle_tracking", overrides=[
            f"task.reference.timing.cruise_speed={v}", f"task.reference.timing.distance={v * (40.0 - v)}",
            f"limits.v_max={max(3.0, 1.5 * v)}", *overrides])
        case = run_case(scenario, scenario.starts[0])
        traj = case.trajectory
        after = traj.t >= scenario.task.params.transient
        beta = np.degrees(np.arctan2(np.abs(traj.lateral_velocity[after]), np.abs(traj.v[after])))
        radius = scenario.task.params.reference.radius
        m = case.metrics
        print(f"| {v:g} | {v * v / radius:.2f} | {m['kinematic_deviation']:.4f} | {m['max_lateral_slip']:.4f} | "
              f"{beta.max():.3f} | {m['rms_cross_track_error']:.4f} |", flush=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    sets = [args[i + 1] for i, a in enumerate(args) if a == "--set"]
    speeds = [float(a) for i, a in enumerate(args) if a != "--set" and (i == 0 or args[i - 1] != "--set")]
    main(speeds or [1.0, 2.0, 3.0], sets)
