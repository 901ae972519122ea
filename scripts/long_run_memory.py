"""Peak memory of a long run: ``wmrsim run SCENARIO --json`` for ``--duration`` seconds in a fresh process.

Runs the command as a child process and reads its peak resident set (``getrusage``'s ru_maxrss of the
children), next to ``python -c "import wmrsim.runner, numba"`` (what any run holds before its first
step) and the run's own wall time. ``record_period`` (a scenario key) decimates the recorded rows; the
metrics that need every step are counted in the loop (docs/performance.md, "Recording").

Usage: ``python scripts/long_run_memory.py [--scenario line_tracking] [--duration 3600]
[--record-period 0.01] [--output PATH]`` (the issue 29 goal: a 1-hour line_tracking run in 300 MB).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path


def _peak_of(cmd: list[str]) -> tuple[float, float, str]:
    """(peak RSS [MB], wall time [s], stdout) of ``cmd`` run alone in a fresh child process."""
    code = ("import resource, subprocess, sys, time; t = time.perf_counter(); "
            f"p = subprocess.run({cmd!r}, capture_output=True, text=True); "
            "w = time.perf_counter() - t; "
            "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, w, p.returncode); "
            "sys.stdout.write(p.stdout); sys.stderr.write(p.stderr[-2000:])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    head, _, rest = out.stdout.partition("\n")
    kib, wall, rc = head.split()
    if int(rc) not in (0, 1):
        sys.exit(f"{' '.join(cmd)} exited {rc}:\n{out.stderr}")
    return int(kib) / 1024.0, float(wall), rest


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="line_tracking")
    parser.add_argument("--duration", type=float, default=3600.0, help="simulated time [s] (default 1 h)")
    parser.add_argument("--record-period", type=float, default=0.01, help="row spacing [s]; 0: every step")
    parser.add_argument("--output", type=Path)
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    sets = ["--set", f"duration={args.duration:g}"]
    if args.record_period:
        sets += ["--set", f"record_period={args.record_period:g}"]
    run = [sys.executable, "-m", "wmrsim.cli", "run", args.scenario, "--json", *sets]
    floor, _, _ = _peak_of([sys.executable, "-c", "import wmrsim.runner, numba"])
    peak, wall, out = _peak_of(run)
    result = json.loads(out)
    figures = {"scenario": args.scenario, "duration_s": args.duration, "record_period_s": args.record_period or None,
               "peak_rss_mb": peak, "imports_rss_mb": floor, "wall_s": wall, "sim_steps": result["sim_steps"],
               "passed": result["passed"], "load_average": os.getloadavg()}
    print(f"{args.scenario}, {args.duration:g} s simulated ({result['sim_steps']} physics steps), record_period "
          f"{args.record_period or 'every step'}: peak RSS {peak:.0f} MB (imports alone {floor:.0f} MB), "
          f"wall {wall:.0f} s, passed {result['passed']}")
    if args.output:
        args.output.write_text(json.dumps(figures, indent=2) + "\n")


if __name__ == "__main__":
    main()
