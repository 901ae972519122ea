"""Compare two wmrsim baseline files value by value: how many metric values are bit-identical,
how many differ only at rounding level, and which differ more (with their old and new values).

For telling a numerical change (a new summation order, another MuJoCo build) from a behavioural
one, beyond the bench's pass/fail tolerances. Usage:
``python scripts/compare_baselines.py OLD.json NEW.json [--rel 1e-9] [--abs 1e-12] [--json FILE]``; exits 1
when a case's status, pass/fail or failed list changed.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path


def compare(old: dict, new: dict, *, rel: float, abs_: float) -> tuple[int, int, int, list[tuple], list[tuple]]:
    """(values, bit-identical, within rel or abs, [beyond], [status changes]) over the scenarios both hold."""
    n = same = small = 0
    beyond, status = [], []
    for name, entry in old["scenarios"].items():
        other = new["scenarios"].get(name)
        if other is None:
            continue
        for i, (a, b) in enumerate(zip(entry["cases"], other["cases"])):
            if (a["status"], a["passed"], a["failed"]) != (b["status"], b["passed"], b["failed"]):
                status.append((name, i, a["status"], a["passed"], b["status"], b["passed"]))
            for metric, va in a["metrics"].items():
                vb = b["metrics"].get(metric)
                n += 1
                if va == vb:
                    same += 1
                elif va is None or vb is None:
                    beyond.append((math.inf, math.inf, name, i, metric, va, vb))
                else:
                    d = abs(va - vb)
                    r = d / max(abs(va), 1e-300)
                    if r <= rel or d <= abs_:
                        small += 1
                    else:
                        beyond.append((r, d, name, i, metric, va, vb))
    return n, same, small, sorted(beyond, reverse=True), status


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path)
    parser.add_argument("new", type=Path)
    parser.add_argument("--rel", type=float, default=1e-9, help="relative difference counted as rounding")
    parser.add_argument("--abs", type=float, default=1e-12, help="absolute difference counted as rounding")
    parser.add_argument("--json", type=Path, metavar="FILE",
                        help="also write the comparison as JSON (benchmarks/cross_version.json is one: the "
                             "measured MuJoCo 4.0.1 -> 4.1.0 differences the cross-version band must cover)")
    args = parser.parse_args()
    old, new = (json.loads(p.read_text()) for p in (args.old, args.new))
    n, same, small, beyond, status = compare(old, new, rel=args.rel, abs_=args.abs)
    print(f"{n} metric values: {same} bit-identical, {small} within {args.rel:g} relative or {args.abs:g} "
          f"absolute, {len(beyond)} beyond; {len(status)} status or pass/fail changes")
    for r, d, name, i, metric, va, vb in beyond:
        print(f"  {name} case {i} {metric}: {va!r} -> {vb!r} (rel {r:.1e}, abs {d:.1e})")
    for name, i, sa, pa, sb, pb in status:
        print(f"  {name} case {i}: {sa}, passed {pa} -> {sb}, passed {pb}")
    if old.get("environment") != new.get("environment"):
        print(f"environment: {old.get('environment')} -> {new.get('environment')}")
    if args.json is not None:
        data = {
            "old_environment": old.get("environment"), "new_environment": new.get("environment"),
            "values": n, "bit_identical": same, "within": small, "rel": args.rel, "abs": args.abs,
            "beyond": [{"scenario": name, "case": i, "metric": metric, "old": va, "new": vb,
                        "rel": None if r == math.inf else r, "abs": None if d == math.inf else d}
                       for r, d, name, i, metric, va, vb in beyond],
            "status_changes": [{"scenario": name, "case": i, "old": [sa, pa], "new": [sb, pb]}
                               for name, i, sa, pa, sb, pb in status],
        }
        args.json.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")
    return 1 if status else 0


if __name__ == "__main__":
    sys.exit(main())
