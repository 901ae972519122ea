"""Numerical error against wall time for MuJoCo's integrators, one scenario per robot.

For each robot's scenario (line_tracking, car_circle_tracking, skid_circle_tracking by default), runs
its first case with ``integrator`` euler, implicitfast and rk4 at ``timestep`` 2, 1, 0.5 and 0.25 ms,
with the inner loop at 500 Hz and the control period as the scenario sets it (so that every step is
admissible and the controllers are the same in every run: DESIGN.md "Rates and numerics"). The error
of a run is measured against a reference run (rk4 at 1/16 ms):

- ``path_error`` [m]: the largest distance between the run's path and the reference's, at the
  instants both record (every 2 ms);
- ``metric_error``: |metric - reference metric| for the scenario's first scored metric.

Wall time is the closed loop's (``CaseResult.loop_wall_time_s``) in this process; the table quotes
it as a ratio to implicitfast at 1 ms measured in the same run (these machines are shared and noisy).
Writes benchmarks/integrators.json and prints a Markdown table. Usage, from the clone's root::

    python scripts/integrators.py [SCENARIO...] [--repeat 3] [--out benchmarks/integrators.json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STEPS = (0.002, 0.001, 0.0005, 0.00025)
INTEGRATORS = ("euler", "implicitfast", "rk4")
REFERENCE = ("rk4", 0.0000625)
RATE = 500
DEFAULT = ("line_tracking", "car_circle_tracking", "skid_circle_tracking")


def _run(name: str, integrator: str, timestep: float, repeat: int):  # noqa: ANN202
    from wmrsim.runner import run_case
    from wmrsim.scenario import load_scenario

    scenario = load_scenario(name, overrides=[f"timestep={timestep!r}", f"integrator={integrator}",
                                              f"inner_loop.rate={RATE}"])
    best = None
    for _ in range(repeat):
        case = run_case(scenario, scenario.starts[0], case=0)
        if best is None or case.loop_wall_time_s < best.loop_wall_time_s:
            best = case
    return scenario, best


def measure(name: str, repeat: int) -> dict:
    reference_scenario, reference = _run(name, *REFERENCE, 1)
    metric = next(iter(reference_scenario.score))
    ref_traj = reference.trajectory
    out = {"scenario": name, "robot": reference_scenario.robot, "metric": metric,
           "reference": {"integrator": REFERENCE[0], "timestep": REFERENCE[1], "value": reference.metrics[metric]},
           "inner_rate": RATE, "runs": []}
    from wmrsim.scenario import ScenarioError

    for integrator in INTEGRATORS:
        for h in STEPS:
            try:
                scenario, case = _run(name, integrator, h, repeat)
            except ScenarioError as exc:  # a step the robot's stiffest constraint does not allow
                reason = exc.problems[0][1] if exc.problems else str(exc)
                out["runs"].append({"integrator": integrator, "timestep": h, "status": "refused", "reason": reason})
                print(f"  {name} {integrator} {h * 1e3:g} ms: refused: {reason}", file=sys.stderr)
                continue
            traj = case.trajectory
            stride, ref_stride = round(0.002 / h), round(0.002 / REFERENCE[1])
            a, b = traj.x[::stride], ref_traj.x[::ref_stride]
            n = min(len(a), len(b))
            path = float(np.hypot(a[:n] - b[:n], traj.y[::stride][:n] - ref_traj.y[::ref_stride][:n]).max())
            value = case.metrics[metric]
            out["runs"].append({"integrator": integrator, "timestep": h, "status": case.status,
                                "path_error": path, "metric": value,
                                "metric_error": None if value is None else abs(value - reference.metrics[metric]),
                                "loop_wall_time_s": case.loop_wall_time_s})
            print(f"  {name} {integrator} {h * 1e3:g} ms: path error {path:.3g} m, {case.loop_wall_time_s:.2f} s",
                  file=sys.stderr)
    base = next(r for r in out["runs"] if r["integrator"] == "implicitfast" and r["timestep"] == 0.001)
    for r in out["runs"]:
        if r["status"] != "refused":
            r["wall_time_ratio"] = r["loop_wall_time_s"] / base["loop_wall_time_s"]
    return out


def markdown(results: list[dict]) -> str:
    lines = []
    for res in results:
        lines += [f"**{res['robot']}** (`{res['scenario']}`, first case; inner loop {res['inner_rate']} Hz; "
                  f"reference {res['reference']['integrator']} at {res['reference']['timestep'] * 1e3:g} ms; "
                  f"metric `{res['metric']}` = {res['reference']['value']:.4g})", "",
                  "| integrator | step | path error [m] | metric error | wall time (x implicitfast at 1 ms) |",
                  "|---|---|---|---|---|"]
        for r in res["runs"]:
            if r["status"] == "refused":
                lines.append(f"| {r['integrator']} | {r['timestep'] * 1e3:g} ms | refused: the step is over half "
                             "the robot's stiffest constraint time constant | - | - |")
                continue
            metric = "-" if r["metric_error"] is None else f"{r['metric_error']:.2g}"
            status = "" if r["status"] == "ok" else f" ({r['status']})"
            lines.append(f"| {r['integrator']} | {r['timestep'] * 1e3:g} ms | {r['path_error']:.2g}{status} | {metric} "
                         f"| {r['wall_time_ratio']:.2f} |")
        lines.append("")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenarios", nargs="*", default=list(DEFAULT))
    parser.add_argument("--repeat", type=int, default=3, help="runs per cell; the fastest is kept (default 3)")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "integrators.json"))
    args = parser.parse_args()
    from wmrsim.bench import environment

    results = [measure(name, args.repeat) for name in args.scenarios]
    Path(args.out).write_text(json.dumps({"environment": environment(), "command": "python scripts/integrators.py "
                                          + " ".join(sys.argv[1:]), "results": results}, indent=1) + "\n")
    print(markdown(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
