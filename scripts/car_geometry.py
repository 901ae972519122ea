"""Ackermann geometry and turning radius of models/carlike.xml, measured on MuJoCo (README figures).

For each steering angle phi: drive at 0.3 m/s under computed torque, then report the knuckles'
largest equality-constraint violation (knuckle - polynomial(phi)) while the steering turns in
(at up to 3.2 rad/s), and, once steady, their error against exact Ackermann
[deg], the relative error of cot(delta_outer) - cot(delta_inner) against track / wheelbase, and the
circle radius of P against L / tan(phi). ``--soft`` uses MuJoCo's default equality solref (0.02 s)
instead of the model's 0.005 s. Usage: python scripts/car_geometry.py [--soft]
"""

from __future__ import annotations

import math
import sys

import numpy as np

from wmrsim.kinematics import Pose, ackermann_angles
from wmrsim.robots import CarLike
from wmrsim.robots.carlike import _poly
from wmrsim.world import build_world

sys.path.insert(0, "tests")
from test_carlike import _drive  # noqa: E402  (the tests' driving helper)


class SoftCar(CarLike):
    def mjcf_model(self):
        spec = super().mjcf_model()
        for eq in spec.equalities:
            eq.solref = [0.02, 1.0]
        return spec


def main(soft: bool) -> None:
    print("| phi [rad] | equality violation, steering in [deg] | vs exact Ackermann [deg] "
          "| cot identity error [%] | radius error [%] |")
    print("|---|---|---|---|---|")
    for phi in (-0.4, -0.2, 0.1, 0.25, 0.4):
        world = build_world((SoftCar if soft else CarLike)(), Pose(0, 0, 0), timestep=0.001)
        p = world.robot.params
        everything = _drive(world, 0.3, phi, 6.0, record_from=0.0)  # the steering turns in during 0.25 s
        _, _, phis, left, right, _ = everything.T
        violation = max(np.abs(left - [_poly(p.poly_left, f) for f in phis]).max(),
                        np.abs(right - [_poly(p.poly_right, f) for f in phis]).max())
        rows = everything[1500:]  # after 1.5 s: steady
        x, y, phis, left, right, _ = rows.T
        exact = np.array([ackermann_angles(f, wheelbase=p.L, half_track=p.b) for f in phis])
        ackermann = max(np.abs(left - exact[:, 0]).max(), np.abs(right - exact[:, 1]).max())
        inner, outer = (left, right) if phi > 0 else (right, left)
        cot = np.abs(np.abs(1 / np.tan(outer) - 1 / np.tan(inner)) / (2 * p.b / p.L) - 1).max()
        A = np.column_stack([x, y, np.ones_like(x)])
        D, E, F = np.linalg.lstsq(A, -(x**2 + y**2), rcond=None)[0]
        radius = math.sqrt(D * D / 4 + E * E / 4 - F)
        r_err = abs(radius / (p.L / math.tan(abs(phi))) - 1)
        print(f"| {phi:+.2f} | {math.degrees(violation):.4f} | {math.degrees(ackermann):.4f} | {100 * cot:.3f} | "
              f"{100 * r_err:.3f} |", flush=True)


if __name__ == "__main__":
    main("--soft" in sys.argv[1:])
