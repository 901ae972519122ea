"""The suite table of docs/numerics.md from the convergence record (benchmarks/convergence.json).

One row per scenario: its first scored metric's value and numerical error at the scenario's step,
the smallest margin / error of its scored thresholds, and kinematic_deviation with its error.

    python scripts/convergence_table.py [benchmarks/convergence.json]
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

NOTES = {"line_tracking_odometry": " (quantized encoders)"}


def _quantity(value: float, error: float, unit: str) -> str:
    scale, shown = (1000.0, " mm") if unit == "m" else (1.0, "" if unit in ("-", "", None) else f" {unit}")
    v, e = value * scale, error * scale
    if unit == "m" and e < 1e-4:
        err = f"< 0.0001{shown}"
    else:
        err = f"{e:.1g}{shown}" if e else f"0{shown}"
    return f"{v:.4g}{shown} ± {err}"


def rows(record: dict) -> list[str]:
    out = []
    for name, entry in sorted(record["scenarios"].items()):
        metrics = entry["metrics"]
        scored = {k: m for k, m in metrics.items() if m.get("bound")}
        main = next(iter(scored))
        m = scored[main]
        ratios = [s["margin"] / s["error"] if s["error"] else math.inf for s in scored.values()]
        kd = metrics["kinematic_deviation"]
        out.append(f"| {name} | `{main}` | {_quantity(m['values'][0], m['error'], m['unit'])} | {min(ratios):.3g} | "
                   f"{_quantity(kd['values'][0], kd['error'], kd['unit'])}{NOTES.get(name, '')} |")
    return out


if __name__ == "__main__":
    path = Path(sys.argv[1] if len(sys.argv) > 1 else "benchmarks/convergence.json")
    print("| scenario | main scored metric | value ± numerical error | smallest margin / error | kinematic_deviation ± error |")
    print("|---|---|---|---|---|")
    print("\n".join(rows(json.loads(path.read_text()))))
