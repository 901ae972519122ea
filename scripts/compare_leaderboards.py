"""Two leaderboards side by side: each (row, controller)'s MuJoCo main metric and pass/fail in both.

For example, the car on slip tyres (the committed leaderboard) against MuJoCo's friction:

    wmrsim leaderboard car_line_tracking car_circle_tracking car_circle_fast car_figure8_tracking \\
        car_lap_kanayama car_lap_pure_pursuit car_lap_stanley car_parking \\
        --set tyres.model=coulomb --output /tmp/coulomb.json
    python scripts/compare_leaderboards.py /tmp/coulomb.json benchmarks/leaderboard.json

Prints a Markdown table of the rows both share, with the ratio of B's value to A's.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def entries(path: Path) -> dict[tuple[str, str], dict]:
    data = json.loads(path.read_text())
    return {(row["name"], e["controller"]): {**e["mujoco"], "unit": row["unit"], "metric": row["main_metric"]}
            for row in data["rows"] for e in row["entries"] if e.get("mujoco")}


def main(a: Path, b: Path) -> None:
    first, second = entries(a), entries(b)
    print(f"| row | controller | main metric | {a.name} | {b.name} | ratio |")
    print("|---|---|---|---|---|---|")
    for key in sorted(first.keys() & second.keys()):
        x, y = first[key], second[key]

        def cell(e: dict) -> str:
            if e.get("main") is None:
                return f"{e['status']}"
            return f"{e['main']:.3g} {e['unit']} ({'pass' if e['passed'] else 'FAIL'})"

        ratio = (f"{y['main'] / x['main']:.3g}" if x.get("main") and y.get("main") is not None else "-")
        print(f"| {key[0]} | `{key[1]}` | {x['metric']} | {cell(x)} | {cell(y)} | {ratio} |")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(Path(sys.argv[1]), Path(sys.argv[2]))
