"""Convergence of the two time-varying parking laws from the same start (a figure for the README).

Runs parking_samson and parking_chained_form from one start on the chosen plant, longer than the
bundled 20 s, and plots (log scale) the distance to the goal, the heading error and, for
chained_form, the homogeneous norm rho with its fitted exponential. Needs the ``plots`` extra.

    python scripts/plot_parking_convergence.py --out parking_convergence.png [--plant kinematic]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import wmrsim
from wmrsim.controllers.stabilization import homogeneous_norm
from wmrsim.kinematics import Pose
from wmrsim.runner import simulate
from wmrsim.scenario import Plant


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="parking_convergence.png")
    parser.add_argument("--plant", choices=[p.value for p in Plant], default="kinematic")
    parser.add_argument("--start", default="[0.0, 0.5, 0.0]", help="start pose [x, y, theta] (YAML)")
    parser.add_argument("--duration", type=float, default=60.0)
    args = parser.parse_args()
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("this script needs matplotlib: pip install 'wmrsim[plots]'", file=sys.stderr)
        return 2

    fig, ax = plt.subplots(figsize=(8, 4.5))
    goal = Pose(0.0, 0.0, 0.0)
    for name, colour in (("parking_samson", "tab:orange"), ("parking_chained_form", "tab:blue")):
        scenario = wmrsim.load_scenario(
            name, overrides=[f"plant={args.plant}", f"start={args.start}", f"duration={args.duration}"]
        )
        traj, _ = simulate(scenario, scenario.starts[0])
        step = max(1, len(traj) // 4000)
        t = traj.t[::step]
        distance = np.hypot(traj.x, traj.y)[::step]
        heading = np.abs(traj.theta)[::step]
        ax.semilogy(t, distance, color=colour, label=f"{scenario.controller.type}: distance [m]")
        ax.semilogy(t, heading, color=colour, ls=":", label=f"{scenario.controller.type}: |heading error| [rad]")
        if scenario.controller.type == "chained_form":
            poses = zip(traj.x[::step], traj.y[::step], traj.theta[::step])
            rho = np.array([homogeneous_norm(Pose(x, y, th), goal) for x, y, th in poses])
            late = t > min(10.0, t[-1] / 2)  # past the transient
            slope, offset = np.polyfit(t[late], np.log(rho[late]), 1)
            ax.semilogy(t, rho, color=colour, ls="--", lw=1, label="chained_form: rho")
            ax.semilogy(t, np.exp(offset + slope * t), color="k", ls="--", lw=0.8,
                        label=f"exp fit of rho: rate {-slope:.3f} 1/s")
    ax.set_xlabel("t [s]")
    ax.set_ylim(1e-7, 2.0)
    ax.set_title(f"Time-varying parking from {args.start} ({args.plant} plant)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
