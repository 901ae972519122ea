"""Each bundled scenario's numerical error, with the clocks tied to the physics step and without.

*Before* (wmrsim 0.2.0 until this change): the inner loop ran at every physics step and the integrator was
implicitfast, so refining ``timestep`` also changed the controllers. That design is replayed here with
``inner_loop.rate`` = 1 / timestep at every level and ``integrator: implicitfast``. *After*: the
scenario as shipped (the inner loop at its own rate, RK4), refined as ``wmrsim converge`` does. For
each scenario: its main (first scored) metric and ``kinematic_deviation``, with the numerical error
of each at the scenario's own step (``wmrsim.convergence``: Richardson over h, h/2, h/4).

Writes benchmarks/numerics_before_after.json and prints a Markdown table. Usage, from the clone's root
(about ten suite runs of CPU)::

    python scripts/numerics_before_after.py [SCENARIO...] [--workers 2]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenarios", nargs="*")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "numerics_before_after.json"))
    args = parser.parse_args()
    from wmrsim import bench, convergence

    floors = bench.load_tolerances(None).floors
    before_overrides = ["integrator=implicitfast"]
    tied = lambda s, k: [f"inner_loop.rate={1.0 / (s.timestep / 2 ** k)!r}"]  # noqa: E731
    before = convergence.converge(bench.suite(args.scenarios, overrides=before_overrides), overrides=before_overrides,
                                  per_level=tied, workers=args.workers, floors=floors)
    after = convergence.converge(bench.suite(args.scenarios), workers=args.workers, floors=floors)
    rows = []
    for b, a in zip(before, after):
        main = next((m for m in a.metrics if m != "kinematic_deviation"), "kinematic_deviation")
        row = {"scenario": a.scenario, "main_metric": main}
        for label, study in (("before", b), ("after", a)):
            for metric, key in ((main, "main"), ("kinematic_deviation", "kd")):
                m = study.metrics.get(metric)
                row[f"{label}_{key}"] = None if m is None else {"value": m.values[0], "error": m.error, "order": m.order}
        rows.append(row)
    Path(args.out).write_text(json.dumps({"environment": bench.environment(), "rows": rows}, indent=1) + "\n")

    def cell(x):  # noqa: ANN001, ANN202
        if x is None or x["value"] is None or x["error"] is None:
            return "-"
        share = x["error"] / abs(x["value"]) * 100 if x["value"] else 0.0
        return f"{x['value']:.3g} ± {x['error']:.1g} ({share:.0f}%)"

    print("| scenario | main metric | before | after | kinematic_deviation before | after |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['scenario']} | {r['main_metric']} | {cell(r['before_main'])} | {cell(r['after_main'])} | "
              f"{cell(r['before_kd'])} | {cell(r['after_kd'])} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
