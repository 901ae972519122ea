"""Speedup of the local sweep backend: an 8-case sweep on 2 workers against 1 (target >= 1.7x).

The sweep is the bundled ``parking`` scenario's 8 start poses at its full 12 s. Each timing is the
wall time of ``wmrsim.sweep.run_sweep`` from the call to the last row written, pool start-up
included; the best of ``--repeats`` runs is kept, and each run's own ratio (1 worker, then 2 workers,
back to back) is printed too. The rows of all runs must be identical.

    python scripts/sweep_speedup.py [--workers 2] [--repeats 1] [--duration 12]

The 1-minute load average is printed before and after: on a shared machine it explains a low figure.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from wmrsim import sweep


def timed_run(spec: sweep.Sweep, workers: int, directory: Path, tag: str) -> tuple[float, list[dict]]:
    results = directory / f"{tag}.jsonl"
    began = time.perf_counter()
    sweep.run_sweep(spec, results, workers=workers, progress=False)
    elapsed = time.perf_counter() - began
    return elapsed, sorted(sweep.read_rows(results), key=lambda r: r["case"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="workers of the parallel run (default 2)")
    parser.add_argument("--repeats", type=int, default=1, help="runs of each configuration; the best counts")
    parser.add_argument("--duration", type=float, default=12.0, help="simulated seconds per case (default 12)")
    args = parser.parse_args(argv)

    spec = sweep.make_sweep("parking", axes={}, overrides=[f"duration={args.duration}"])
    n_cases = len(sweep.cases(spec))
    print(f"{n_cases}-case sweep (parking, {args.duration:g} s per case), {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.2f}")
    times: dict[int, list[float]] = {1: [], args.workers: []}
    reference = None
    with tempfile.TemporaryDirectory() as tmp:
        for repeat in range(args.repeats):
            for workers in (1, args.workers):
                elapsed, rows = timed_run(spec, workers, Path(tmp), f"w{workers}_r{repeat}")
                reference = reference or rows
                if rows != reference:
                    print("rows differ between runs: the sweep is not deterministic", file=sys.stderr)
                    return 1
                times[workers].append(elapsed)
            print(f"  run {repeat + 1}: 1 worker {times[1][-1]:.2f} s, {args.workers} workers "
                  f"{times[args.workers][-1]:.2f} s: {times[1][-1] / times[args.workers][-1]:.2f}x")
    serial, parallel = min(times[1]), min(times[args.workers])
    pairs = [a / b for a, b in zip(times[1], times[args.workers])]
    print(f"best of {args.repeats}: 1 worker {serial:.2f} s, {args.workers} workers {parallel:.2f} s: "
          f"speedup {serial / parallel:.2f}x (median of the runs' own ratios {statistics.median(pairs):.2f}x; "
          f"load average now {os.getloadavg()[0]:.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
