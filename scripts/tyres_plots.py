"""The plots of docs/tyres.md: radius against speed and F_y against the slip angle, each against the
single-track oracle, and the skid-steer's chi against the radius. Needs ``wmrsim[plots]``.

Reads benchmarks/tyres.json (``python scripts/tyres_validation.py``) and runs the force curves and
the skid-steer's arcs itself (about 1 min); writes docs/images/tyres_radius.png,
docs/images/tyres_force.png and docs/images/skid_chi.png.

    python scripts/tyres_plots.py
"""

from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit("tyres_plots.py needs matplotlib: pip install 'wmrsim[plots]'")
import numpy as np

from tests.test_tyres import _one_tyre, single_track  # noqa: E402  (the oracle lives with its tests)

OUT = ROOT / "docs" / "images"


def radius_plot(data: dict) -> None:
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for phi, colour in zip(data["angles"], ("tab:blue", "tab:orange", "tab:green")):
        rows = [r for r in data["rows"] if r["phi"] == phi]
        speeds = np.linspace(0.5, 5.0, 40)
        ax.plot(speeds, [single_track(v, phi)["R"] for v in speeds], color=colour, lw=1, label=f"oracle, phi {phi}")
        for model, marker in (("linear", "o"), ("coulomb", "x")):
            pts = [(r[model]["com_speed"], r[model]["R"]) for r in rows
                   if "R" in r[model] and r[model]["steady"]]
            if pts:
                ax.plot(*zip(*pts), marker, color=colour, ms=5, mfc="none" if model == "linear" else colour,
                        label=f"{model}, phi {phi}")
    ax.set_xlabel("speed of the centre of mass [m/s]")
    ax.set_ylabel("radius of the centre of mass [m]")
    ax.set_title("Steady cornering: the car on slip tyres against the single-track oracle")
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(OUT / "tyres_radius.png", dpi=110)


def force_plot() -> None:
    alphas = np.linspace(0.0, 0.6, 40)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for model in ("linear", "pacejka"):
        ax.plot(np.degrees(alphas), [_one_tyre(model, 0.0, a)[1] for a in alphas], label=model)
    ax.plot(np.degrees(alphas[:12]), 1.0 * 5.0 * 10.0 * alphas[:12], "k--", lw=0.8, label="mu C_S F_z alpha")
    ax.set_xlabel("slip angle [deg]")
    ax.set_ylabel("lateral force F_y [N] (F_z 10 N, mu 1, C_S 5)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(OUT / "tyres_force.png", dpi=110)


def chi_plot() -> None:
    from skid_chi import measure
    from wmrsim.kinematics import Pose
    from wmrsim.robots.skidsteer import SkidSteerDiffDriveModel
    from wmrsim.world import build_world

    q = build_world(SkidSteerDiffDriveModel(), Pose(0.0, 0.0, 0.0), timestep=0.001).robot.params
    radii = (0.5, 0.75, 1.0, 1.5, 2.0)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for v in (0.3, 1.0):
        chis = []
        for radius in radii:
            omega = v / radius
            chis.append(measure(1.0, (v - q.b * omega) / q.r, (v + q.b * omega) / q.r, tyres="linear")["chi"])
        ax.plot(radii, chis, "o-", label=f"linear tyres, {v} m/s")
    ax.axhline(1.0 + (q.a / q.b) ** 2, color="k", ls="--", lw=0.8, label="Coulomb friction: 1 + (a/b)^2")
    ax.set_xlabel("radius of the arc [m]")
    ax.set_ylabel("chi")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT / "skid_chi.png", dpi=110)


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    radius_plot(json.loads((ROOT / "benchmarks" / "tyres.json").read_text()))
    force_plot()
    chi_plot()
    print(f"wrote {OUT}/tyres_radius.png, tyres_force.png, skid_chi.png")


if __name__ == "__main__":
    main()
