"""The car's steady-state cornering on each tyre model against the single-track oracle (docs/tyres.md).

For each steering angle phi and speed of P it drives the bundled car at constant (v, omega) for 8 s
and fits a circle to its centre of mass over the last 2 s; the oracle is tests/test_tyres.py's
steady-state single-track model with the same mass, geometry and f1tenth_gym's tyres. Writes
benchmarks/tyres.json and prints the table.

    python scripts/tyres_validation.py [--output benchmarks/tyres.json]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.test_tyres import single_track, steady_circle  # noqa: E402  (the oracle lives with its tests)

ANGLES = (0.1, 0.2, 0.3)
SPEEDS = (1.0, 2.0, 3.0, 4.0, 5.0)
MODELS = ("coulomb", "linear", "pacejka")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=Path("benchmarks/tyres.json"))
    args = parser.parse_args()
    rows = []
    print(f"{'phi':>4} {'v':>4} {'a_y [g]':>8} {'oracle R':>9} " + " ".join(f"{m + ' R':>12} {'dev':>7}" for m in MODELS))
    for phi in ANGLES:
        for v in SPEEDS:
            row = {"phi": phi, "speed": v}
            for model in MODELS:
                try:
                    radius, com_speed, residual = steady_circle(v, phi, {"model": model})
                except AssertionError as exc:  # diverged
                    row[model] = {"diverged": str(exc)}
                    continue
                row[model] = {"R": radius, "com_speed": com_speed, "residual": residual}
            ref = row["linear"].get("com_speed", v)
            oracle = single_track(ref, phi)
            row["oracle"] = {"R": oracle["R"], "a_y": oracle["a_y"]}
            for model in MODELS:
                if "R" in row[model]:
                    row[model]["deviation"] = row[model]["R"] / oracle["R"] - 1.0
                    row[model]["steady"] = row[model]["residual"] < 1e-3
            rows.append(row)

            def cell(m: str) -> str:
                c = row[m]
                if "R" not in c:
                    return f"{'diverged':>12} {'':>7}"
                flag = "" if c["steady"] else "*"
                return f"{c['R']:11.4f}{flag:1} {100 * c['deviation']:+6.2f}%"

            print(f"{phi:4.1f} {v:4.1f} {oracle['a_y']:8.3f} {oracle['R']:9.4f} " + " ".join(cell(m) for m in MODELS),
                  flush=True)
    print("* not a steady circle (the fit's rms residual over 1 mm): past the friction limit")
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps({"angles": ANGLES, "speeds": SPEEDS, "rows": rows}, indent=2) + "\n")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
