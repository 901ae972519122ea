"""Error against one swept axis (delay, friction), from ``wmrsim sweep`` results files.

    python scripts/robustness_table.py RESULTS.jsonl [RESULTS.jsonl ...] [-o DIR]

For each results file (one sweep, one swept axis, e.g. ``sweeps/delay_line_tracking.yaml``) and
each value of its axis: the number of cases that ran and passed and the RMS errors: tracking
sweeps give rms_position_error and rms_cross_track_error [m] (the worst case); pose sweeps
(parking) give the RMS over the cases of final_position_error [m], the worst one, and the worst
settling_time [s] (inf: a case never settled). Writes
``DIR/robustness.md`` (one Markdown table per file) and ``DIR/robustness.png`` (one panel per file,
error against the axis, log scale), and prints the tables. DIR: the first file's folder by default.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import defaultdict
from pathlib import Path

#: row keys that are not axes (the sweep's bookkeeping)
ROW_KEYS = {"case", "sweep", "status", "passed", "failed", "error", "time"}


def read_rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def swept_axis(rows: list[dict]) -> str:
    """The one column (a dotted key path) whose values differ between rows."""
    candidates = [k for k in rows[0] if "." in k and k not in ROW_KEYS and k != "start"]
    varying = [k for k in candidates if len({json.dumps(r.get(k)) for r in rows}) > 1]
    return (varying or candidates)[0]


def _rms(values: list[float]) -> float:
    return math.sqrt(sum(v * v for v in values) / len(values)) if values else math.nan


def table(rows: list[dict]) -> tuple[str, list[str], list[tuple]]:
    """(axis, column names, one tuple per axis value): cases, passed, then the error columns [m]."""
    axis = swept_axis(rows)
    groups: dict[float, list[dict]] = defaultdict(list)
    for row in rows:
        groups[row[axis]].append(row)
    tracking = "rms_position_error" in rows[0]
    names = (["rms_position_error (worst) [m]", "rms_cross_track_error (worst) [m]"] if tracking
             else ["final_position_error (RMS over cases) [m]", "final_position_error (worst) [m]",
                   "settling_time (worst) [s]"])
    out = []
    for value in sorted(groups):
        group = groups[value]
        ok = [r for r in group if r["status"] == "ok"]
        if tracking:
            errors = (max((r["rms_position_error"] for r in ok), default=math.nan),
                      max((r["rms_cross_track_error"] for r in ok), default=math.nan))
        else:
            finals = [r["final_position_error"] for r in ok]
            settling = [r.get("settling_time") for r in ok]
            worst = math.inf if None in settling else max(settling, default=math.nan)  # None: never settled
            errors = (_rms(finals), max(finals, default=math.nan), worst)
        out.append((value, len(ok), sum(bool(r["passed"]) for r in group), len(group), *errors))
    return axis, names, out


def markdown(title: str, axis: str, names: list[str], lines: list[tuple]) -> str:
    head = f"| {axis} | ran ok | passed | " + " | ".join(names) + " |"
    rule = "|---:|---:|---:|" + "---:|" * len(names)
    body = [f"| {v:g} | {ok}/{n} | {passed}/{n} | " + " | ".join(f"{e:.4g}" for e in errs) + " |"
            for v, ok, passed, n, *errs in lines]
    return "\n".join([f"### {title}", "", head, rule, *body, ""])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, nargs="+")
    parser.add_argument("-o", "--output", type=Path, default=None)
    args = parser.parse_args(argv)
    missing = [p for p in args.results if not p.exists()]
    if missing:
        print(f"{missing[0]}: no such results file (run the sweep first)", file=sys.stderr)
        return 2
    panels, texts = [], []
    for path in args.results:
        rows = read_rows(path)
        if not rows:
            print(f"{path}: no rows", file=sys.stderr)
            return 2
        axis, names, lines = table(rows)
        texts.append(markdown(path.stem, axis, names, lines))
        panels.append((path.stem, axis, names, lines))
    out = args.output or args.results[0].parent
    out.mkdir(parents=True, exist_ok=True)
    text = "\n".join(texts)
    (out / "robustness.md").write_text(text)
    print(text, end="")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = min(2, len(panels))
    rows_n = math.ceil(len(panels) / cols)
    fig, axes = plt.subplots(rows_n, cols, figsize=(6.0 * cols, 3.8 * rows_n), layout="constrained", squeeze=False)
    for ax, (title, axis, names, lines) in zip(axes.flat, panels):
        x = [line[0] for line in lines]
        for k, name in enumerate(names[:2]):  # the two position errors [m]
            ax.plot(x, [line[4 + k] for line in lines], marker="o", label=name)
        ax.set(title=title, xlabel=axis, ylabel="error [m]", yscale="log")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    fig.savefig(out / "robustness.png", dpi=120)
    print(f"wrote {out / 'robustness.md'} and {out / 'robustness.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
