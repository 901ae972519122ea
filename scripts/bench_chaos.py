"""Find the benchmark's chaotic metrics: perturb each case's start by 1e-9 and measure the spread.

A metric is chaotic where a perturbation far below any physical resolution (1e-9 m in x or y, 1e-9 rad
in theta) moves it by far more than round-off: the goalkeeper's ball contacts amplify it. Such a metric
cannot be compared across MuJoCo releases at round-off; `wmrsim bench` compares it with a tolerance from
this spread, or on pass/fail only (benchmarks/tolerances.yaml, ``cross_version.chaotic``), and
tests/test_bench.py checks that the tolerances cover what this script measured.

Writes benchmarks/chaos.json: per (scenario, metric), the largest spread over the cases and the three
perturbations (absolute, in the metric's unit, and relative to the nominal value) and whether an outcome
(status, passed) flipped. Usage (from the clone's root, about four suite runs of CPU)::

    python scripts/bench_chaos.py [SCENARIO...] [--set KEY.PATH=VALUE] [--workers 2] [--delta 1e-9]
        [--out benchmarks/chaos.json]

(no scenario: the whole benchmark suite, as ``wmrsim bench``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: relative spread above which a metric counts as chaotic (round-off moves a physical value by 1e-9 at most)
CHAOTIC_REL = 1e-6


def _perturbations(delta: float) -> list[tuple[float, float, float]]:
    return [(delta, 0.0, 0.0), (0.0, delta, 0.0), (0.0, 0.0, delta)]


def _run_one(scenario, index: int, offset: tuple[float, float, float]):  # noqa: ANN001, ANN202
    from wmrsim.kinematics import Pose
    from wmrsim.runner import run_case

    x, y, theta = scenario.starts[index]
    case = run_case(scenario, Pose(x + offset[0], y + offset[1], theta + offset[2]), case=index)
    return case.status, case.passed, case.metrics


def measure(names: list[str] = (), *, overrides: list[str] = (), workers: int, delta: float) -> dict:
    from concurrent.futures import ProcessPoolExecutor

    from wmrsim import bench
    from wmrsim.metrics import METRICS

    tolerances = bench.load_tolerances(ROOT / "benchmarks" / "tolerances.yaml")

    scenarios = bench.suite(names, overrides=overrides)
    offsets = [(0.0, 0.0, 0.0), *_perturbations(delta)]
    jobs = [(s, i, o) for s in scenarios for i in range(len(s.starts)) for o in offsets]
    with ProcessPoolExecutor(workers) as pool:
        results = list(pool.map(_run_one, *zip(*jobs), chunksize=1))
    done = {(s.name, i, o): r for (s, i, o), r in zip(jobs, results)}
    entries = []
    for s in scenarios:
        spread: dict[str, dict] = {}
        for i in range(len(s.starts)):
            status0, passed0, nominal = done[(s.name, i, offsets[0])]
            for o in offsets[1:]:
                status, passed, metrics = done[(s.name, i, o)]
                for metric, a in nominal.items():
                    b = metrics.get(metric)
                    e = spread.setdefault(metric, {"scenario": s.name, "metric": metric, "max_abs": 0.0,
                                                   "max_rel": 0.0, "case": None, "value": None,
                                                   "outcome_changed": False})
                    e["outcome_changed"] |= (status, passed) != (status0, passed0)
                    if a is None or b is None:
                        if (a is None) != (b is None):
                            e["max_abs"] = e["max_rel"] = math.inf
                            e["case"] = i
                        continue
                    d = abs(a - b)
                    r = d / max(abs(a), abs(b)) if d else 0.0
                    if r > e["max_rel"] or e["value"] is None:
                        e["max_abs"], e["max_rel"], e["case"], e["value"] = d, r, i, a
        for metric, e in sorted(spread.items()):
            unit = METRICS.get(metric).unit if metric in METRICS else "-"
            floor = tolerances.floor(unit)
            e["unit"] = unit
            e["chaotic"] = bool(e["max_rel"] > CHAOTIC_REL and e["max_abs"] > floor)
            entries.append(e)
    return {"delta": delta, "perturbations": [list(o) for o in offsets[1:]], "chaotic_rel": CHAOTIC_REL,
            "entries": [{k: (None if isinstance(v, float) and math.isinf(v) else v) for k, v in e.items()}
                        for e in entries]}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", help="scenario names or files (default: the benchmark suite)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE",
                        help="override a field of every scenario, as `wmrsim run --set`")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--delta", type=float, default=1e-9, help="the perturbation of x [m], y [m], theta [rad]")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "chaos.json")
    args = parser.parse_args()
    import mujoco

    began = time.perf_counter()
    data = measure(args.scenarios, overrides=args.set, workers=args.workers, delta=args.delta)
    data["mujoco"] = mujoco.__version__
    data["wall_time_s"] = round(time.perf_counter() - began, 1)
    args.out.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")
    chaotic = [e for e in data["entries"] if e["chaotic"]]
    print(f"wrote {args.out}: {len(data['entries'])} (scenario, metric) pairs, {len(chaotic)} chaotic "
          f"(mujoco {data['mujoco']}, {data['wall_time_s']} s)")
    for e in sorted(chaotic, key=lambda e: (e["scenario"], e["metric"])):
        rel = "inf" if e["max_rel"] is None else f"{e['max_rel']:.2g}"
        print(f"  {e['scenario']} {e['metric']}: spread rel {rel} (case {e['case']})"
              + (", an outcome flipped" if e["outcome_changed"] else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
