"""MPC solve time per control call: PythonRobotics' linear MPC (cvxpy) beside wmrsim's MPC controllers.

    MUJOCO_GL=egl python scripts/mpc_solve_time.py --pythonrobotics /tmp/PythonRobotics \
        [--calls 200] [--horizons 5,10,20,40] [--json benchmarks/mpc_solve_time.json] [--markdown]

For each horizon N (prediction steps) it times, with ``time.perf_counter``, K = ``--calls``
consecutive calls of

- PythonRobotics (``PathTracking/model_predictive_speed_and_steer_control``, the kinematic bicycle,
  DT = 0.2 s): ``linear_mpc_control(xref, xbar, x0, dref)`` on one tracking problem built as their
  ``main()`` builds it: their switch-back course from their cubic-spline helper (dl = 1 m), their
  speed profile and ``smooth_yaw``, their ``State`` at the course's start moving at TARGET_SPEED (so
  the reference spans the horizon), ``calc_ref_trajectory`` and ``predict_motion`` with zero inputs
  (the first pass of their ``iterative_linear_mpc_control``). The module is imported from the
  checkout unmodified; the horizon is set as its module attribute ``T`` (configuration, as one would
  edit the constant; its functions read it at call time). Each call rebuilds the cvxpy problem and
  solves it with the solver their code names (their design, measured as it is). The solver and its
  own share of the time (``solver_stats``) come from a separate, shorter pass (K/10 calls, at least 5)
  with ``cvxpy.Problem.solve`` wrapped, so the timed calls run untouched.
- wmrsim: ``controller.command(obs, t)`` of ``mpc_tracking`` on ``circle_tracking`` and
  ``car_circle_tracking`` and of ``mpc_dynamic`` on ``car_circle_fast``, the scenario's controller
  replaced by ``{type: <mpc>, horizon: N}`` (the other parameters at their defaults), at the first
  control instants of ``ClosedLoop`` on the MuJoCo plant; with the OSQP iterations per call
  (the controller's ``iterations``).

On both sides one call before the K is timed and reported apart (``first``: imports, set-up) and
left out of the statistics (median, p95, max [ms]). Prints the machine line (python, numpy, cvxpy,
osqp, cpus, load average) and a table (``--markdown``: a Markdown table), and writes the JSON file
(``--json -``: nowhere). A part that cannot run (no checkout, no cvxpy, no such controller) is
skipped with a note.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import importlib.metadata
import importlib.util
import inspect
import json
import os
import platform
import re
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("MPLBACKEND", "Agg")  # their module imports matplotlib.pyplot

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PR_MODULE = "PathTracking/model_predictive_speed_and_steer_control/model_predictive_speed_and_steer_control.py"
WMRSIM_CASES = (("mpc_tracking", "circle_tracking"), ("mpc_tracking", "car_circle_tracking"),
                ("mpc_dynamic", "car_circle_fast"))


def version(dist: str) -> str | None:
    with contextlib.suppress(importlib.metadata.PackageNotFoundError):
        return importlib.metadata.version(dist)
    return None


def stats(seconds: list[float]) -> dict:
    """first call [ms] apart; median, p95, max [ms] of the rest."""
    ms = 1e3 * np.asarray(seconds)
    rest = ms[1:]
    return {"calls": len(rest), "first_ms": float(ms[0]) if len(ms) else None,
            **({"median_ms": float(np.median(rest)), "p95_ms": float(np.percentile(rest, 95)),
                "max_ms": float(rest.max())} if len(rest) else {})}


def pythonrobotics_module(checkout: Path):
    """Their MPC module, imported from ``checkout`` as it is (the checkout's root first on sys.path, for
    its ``utils`` and ``PathPlanning`` imports)."""
    path = checkout / PR_MODULE
    if not path.is_file():
        raise FileNotFoundError(f"no {PR_MODULE} under {checkout}")
    sys.path[:0] = [str(checkout), str(path.parent)]
    return importlib.import_module(path.stem)


def pythonrobotics_rows(checkout: Path, horizons: list[int], calls: int) -> tuple[list[dict], dict]:
    import cvxpy

    mpc = pythonrobotics_module(checkout)
    named = re.findall(r"solver=cvxpy\.(\w+)", inspect.getsource(mpc.linear_mpc_control))
    dl = 1.0  # their main()'s course tick
    cx, cy, cyaw, ck = mpc.get_switch_back_course(dl)
    sp = mpc.calc_speed_profile(cx, cy, cyaw, mpc.TARGET_SPEED)
    cyaw = mpc.smooth_yaw(cyaw)  # as do_simulation does
    state = mpc.State(x=cx[0], y=cy[0], yaw=cyaw[0], v=mpc.TARGET_SPEED)
    rows = []
    for n in horizons:
        mpc.T = n  # configuration of the unmodified module: its functions read T at call time
        xref, _, dref = mpc.calc_ref_trajectory(state, cx, cy, cyaw, ck, sp, dl, 0)
        x0 = [state.x, state.y, state.v, state.yaw]
        xbar = mpc.predict_motion(x0, [0.0] * n, [0.0] * n, xref)
        times, failed = [], 0
        for _ in range(calls + 1):
            began = time.perf_counter()
            out = mpc.linear_mpc_control(xref, xbar, x0, dref)
            times.append(time.perf_counter() - began)
            failed += out[0] is None
        seen, original = [], cvxpy.Problem.solve

        def solve(problem, *a, **kw):  # a pass-through that reads the solver's own stats
            result = original(problem, *a, **kw)
            seen.append((problem.solver_stats.solver_name, problem.solver_stats.solve_time, problem.status))
            return result

        cvxpy.Problem.solve = solve
        try:
            for _ in range(max(5, calls // 10)):
                mpc.linear_mpc_control(xref, xbar, x0, dref)
        finally:
            cvxpy.Problem.solve = original
        solver_ms = [1e3 * s for _, s, _ in seen if s is not None]
        rows.append({"implementation": "PythonRobotics", "problem": "switch_back_course", "horizon": n,
                     "step": mpc.DT, "solver": sorted({name for name, _, _ in seen}), "failed": failed,
                     "status": sorted({status for _, _, status in seen}), **stats(times),
                     "solver_median_ms": float(np.median(solver_ms)) if solver_ms else None})
    info = {"checkout": str(checkout), "module": PR_MODULE, "solver_in_source": named,
            "commit": _commit(checkout), "dt": mpc.DT, "nx": mpc.NX, "nu": mpc.NU}
    return rows, info


def _commit(checkout: Path) -> str | None:
    """The checkout's commit, where it is a git work tree (an exported tree has none)."""
    import subprocess

    with contextlib.suppress(OSError, subprocess.CalledProcessError):
        return subprocess.run(["git", "-C", str(checkout), "rev-parse", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip() or None
    return None


def wmrsim_row(controller: str, name: str, horizon: int, calls: int) -> dict:
    """K + 1 ``command()`` calls of ``controller`` (horizon N) in ``name``'s first case on its plant."""
    import wmrsim
    from wmrsim.runner import ClosedLoop

    scenario = wmrsim.load_scenario(name, overrides=[f"controller={{type: {controller}, horizon: {horizon}}}"])
    loop = ClosedLoop(scenario, scenario.starts[0])
    times = []
    while not loop.done and len(times) <= calls:
        obs = loop.observe()
        if obs is not None:
            began = time.perf_counter()
            cmd = loop.controller.command(obs, obs.t)
            times.append(time.perf_counter() - began)
            loop.apply(cmd)
    iterations = list(getattr(loop.controller, "iterations", None) or [])[1:len(times)]
    params = scenario.controller.params.model_dump()
    return {"implementation": "wmrsim", "controller": controller, "problem": name, "horizon": horizon,
            "step": params.get("step"), "solver": ["OSQP"], "params": params,
            "diverged": loop.diverged.reason if loop.diverged else None, **stats(times),
            "iterations_median": float(np.median(iterations)) if iterations else None,
            "iterations_max": int(max(iterations)) if iterations else None}


def wmrsim_rows(horizons: list[int], calls: int, notes: list[str]) -> list[dict]:
    from wmrsim.registry import UnknownNameError
    from wmrsim.scenario import ScenarioError

    rows = []
    for controller, name in WMRSIM_CASES:
        for n in horizons:
            try:
                rows.append(wmrsim_row(controller, name, n, calls))
            except (ScenarioError, UnknownNameError, ImportError) as exc:  # not there (yet), or not this horizon
                notes.append(f"wmrsim {controller} on {name} skipped: {str(exc).splitlines()[0].split('; known:')[0]}")
                break
            print(f"done wmrsim {controller} {name} N={n}", file=sys.stderr, flush=True)
    return rows


def _f(x: float | None, spec: str = ".3f") -> str:
    return "-" if x is None else format(x, spec)


def table(rows: list[dict], markdown: bool) -> list[str]:
    head = ["implementation", "problem", "N", "step [s]", "calls", "first [ms]", "median [ms]", "p95 [ms]",
            "max [ms]", "solver", "solver median [ms]", "OSQP iter med/max"]
    body = [[r["implementation"] + (f" {r['controller']}" if "controller" in r else ""), r["problem"],
             str(r["horizon"]), _f(r.get("step"), "g"), str(r["calls"]), _f(r["first_ms"]), _f(r.get("median_ms")),
             _f(r.get("p95_ms")), _f(r.get("max_ms")), ",".join(r["solver"]), _f(r.get("solver_median_ms")),
             f"{_f(r.get('iterations_median'), 'g')}/{_f(r.get('iterations_max'), 'g')}"
             if "controller" in r else "-"] for r in rows]
    if markdown:
        return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)] + ["| " + " | ".join(b) + " |" for b in body]
    widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(head)]
    return ["  ".join(c.ljust(w) for c, w in zip(line, widths)) for line in [head, *body]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pythonrobotics", type=Path, default=os.environ.get("PYTHONROBOTICS"),
                        help="a PythonRobotics checkout (default: $PYTHONROBOTICS; absent: that part is skipped)")
    parser.add_argument("--calls", type=int, default=200, help="timed calls per horizon (K)")
    parser.add_argument("--horizons", default="5,10,20,40", help="comma-separated prediction horizons [steps]")
    parser.add_argument("--json", type=Path, default=ROOT / "benchmarks" / "mpc_solve_time.json",
                        help="where to write the results ('-': nowhere)")
    parser.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = parser.parse_args()
    horizons = [int(h) for h in args.horizons.split(",")]
    notes: list[str] = []
    load_before = os.getloadavg()
    rows, pr_info = [], None
    if args.pythonrobotics is None:
        notes.append("PythonRobotics skipped: no --pythonrobotics and no $PYTHONROBOTICS")
    elif importlib.util.find_spec("cvxpy") is None:
        notes.append("PythonRobotics skipped: cvxpy is not installed (pip install cvxpy)")
    else:
        pr_rows, pr_info = pythonrobotics_rows(args.pythonrobotics.resolve(), horizons, args.calls)
        rows += pr_rows
        print("done PythonRobotics", file=sys.stderr, flush=True)
    rows += wmrsim_rows(horizons, args.calls, notes)
    load_after = os.getloadavg()
    machine = {"python": platform.python_version(), "numpy": np.__version__, "cvxpy": version("cvxpy"),
               "osqp": version("osqp"), "clarabel": version("clarabel"), "wmrsim": version("wmrsim"),
               "mujoco": version("mujoco"), "cpus": os.cpu_count(), "machine": platform.machine(),
               "processor": platform.processor() or None}
    print(", ".join(f"{k} {v}" for k, v in machine.items() if v is not None)
          + f", load average {load_before[0]:.2f} before, {load_after[0]:.2f} after, K = {args.calls}")
    if pr_info:
        print(f"PythonRobotics {pr_info['module']} (commit {pr_info['commit'] or 'unknown'}), DT = {pr_info['dt']} s, "
              f"solver named in linear_mpc_control: {', '.join(pr_info['solver_in_source']) or 'none (cvxpy default)'}")
    print("\n".join(table(rows, args.markdown)))
    for note in notes:
        print(f"note: {note}")
    if str(args.json) != "-":
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({
            "description": "MPC solve time per control call, PythonRobotics' linear MPC (cvxpy) beside wmrsim's "
                           "MPC controllers (scripts/mpc_solve_time.py)",
            "calls": args.calls, "horizons": horizons, "machine": machine,
            "load_average": {"before": load_before, "after": load_after},
            "pythonrobotics": pr_info, "notes": notes, "results": rows}, indent=1) + "\n")
        print(f"wrote {args.json}", file=sys.stderr)


if __name__ == "__main__":
    main()
