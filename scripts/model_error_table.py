"""Model error against three inner loops, from the results of ``sweeps/model_error_*.yaml``.

    python scripts/model_error_table.py RESULTS.jsonl [RESULTS.jsonl ...] [-o DIR]

For each results file (one scenario each) and each model error (mass or yaw inertia, -30% to
+30%): computed torque with the true model (the row with ``model_error: {}``), with the wrong
model, and the robust variant; each metric the worst over the file's starts. Prints Markdown
tables and writes ``DIR/model_error.md`` and ``DIR/model_error.png`` (DIR: the first results
file's folder by default).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import defaultdict
from pathlib import Path

#: metrics shown per scenario task: (name, unit scale, unit); missing ones are skipped
METRICS = (
    ("kinematic_deviation", 1000.0, "mm"),
    ("rms_position_error", 1000.0, "mm"),
    ("settling_time", 1.0, "s"),
    ("rms_v_tracking_error", 1000.0, "mm/s"),
    ("rms_omega_tracking_error", 1000.0, "mrad/s"),
)
LOOPS = ("CT true", "CT wrong", "robust")


def read(path: Path) -> list[dict]:
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    if not rows:
        raise SystemExit(f"{path}: no results")
    return rows


def label(error: dict) -> tuple[str, float]:
    """(parameter, percent) of a model_error axis value; ('none', 0) for the true model."""
    if not error:
        return "none", 0.0
    (name, factor), = error.items()
    return name, 100.0 * (float(factor) - 1.0)


def worst(values: list[float | None], name: str) -> float:
    values = [v for v in values if v is not None and math.isfinite(v)]
    return max(values) if values else math.nan


def summarize(rows: list[dict]) -> tuple[dict, list[str]]:
    """{(loop, parameter, percent): {metric: worst value}} and the metrics present."""
    groups: dict[tuple[str, str, float], list[dict]] = defaultdict(list)
    for row in rows:
        param, pct = label(row["inner_loop.model_error"] or {})
        robust = row["inner_loop.type"] == "robust_computed_torque"
        loop = "robust" if robust else ("CT true" if param == "none" else "CT wrong")
        groups[(loop, param, pct)].append(row)
    present = [m for m, _, _ in METRICS if any(m in r for r in rows)]
    return {key: {m: worst([r.get(m) for r in group], m) for m in present} for key, group in groups.items()}, present


def markdown(name: str, summary: dict, metrics: list[str]) -> str:
    units = {m: (s, u) for m, s, u in METRICS}
    head = ["model error"] + [f"{m} [{units[m][1]}] {loop}" for m in metrics for loop in LOOPS]
    lines = [f"### {name}", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    keys = [("none", 0.0)] + sorted({(p, pct) for (_, p, pct) in summary if p != "none"}, key=lambda k: (k[0], k[1]))
    for param, pct in keys:
        cells = ["none (true model)" if param == "none" else f"{param} {pct:+.0f}%"]
        for m in metrics:
            scale = units[m][0]
            for loop in LOOPS:
                if param == "none" and loop == "CT wrong":
                    cells.append("-")
                    continue
                key = (loop, "none", 0.0) if loop == "CT true" else (loop, param, pct)
                value = summary.get(key, {}).get(m, math.nan)
                cells.append(f"{scale * value:.3g}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot(named: list[tuple[str, dict, list[str]]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    units = {m: (s, u) for m, s, u in METRICS}
    fig, axes = plt.subplots(len(named), 2, figsize=(10, 3.6 * len(named)), squeeze=False)
    # one panel row per results file, one column per swept parameter; the first metric of the file
    for row, (name, summary, metrics) in enumerate(named):
        metric = metrics[0]
        scale, unit = units[metric]
        for col, param in enumerate(("mass", "yaw_inertia")):
            ax = axes[row][col]
            pcts = sorted({pct for (_, p, pct) in summary if p == param} | {0.0})
            for loop, style in (("CT wrong", "o-"), ("robust", "s-")):
                ys = [summary.get((loop, param if pct else "none", pct), {}).get(metric, math.nan) * scale
                      if not (pct == 0.0 and loop == "CT wrong") else
                      summary.get(("CT true", "none", 0.0), {}).get(metric, math.nan) * scale for pct in pcts]
                ax.plot(pcts, ys, style, label=loop if loop == "robust" else "computed torque (wrong model)")
            true = summary.get(("CT true", "none", 0.0), {}).get(metric, math.nan) * scale
            ax.axhline(true, color="k", ls="--", lw=1, label="computed torque (true model)")
            ax.set_xlabel(f"model error in {param.replace('_', ' ')} [%]")
            ax.set_ylabel(f"{metric} [{unit}]")
            ax.set_title(name)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", nargs="+", type=Path)
    parser.add_argument("-o", "--output", type=Path, help="folder for model_error.md and .png")
    parser.add_argument("--metrics", nargs="+", choices=[m for m, _, _ in METRICS],
                        help="metrics to tabulate (default: every one the results have)")
    args = parser.parse_args(argv)
    out = args.output or args.results[0].parent
    out.mkdir(parents=True, exist_ok=True)
    named, texts = [], []
    for path in args.results:
        rows = read(path)
        summary, metrics = summarize(rows)
        if args.metrics:
            metrics = [m for m in metrics if m in args.metrics]
        name = path.stem
        named.append((name, summary, metrics))
        texts.append(markdown(name, summary, metrics))
    text = "\n\n".join(texts) + "\n"
    (out / "model_error.md").write_text(text)
    plot(named, out / "model_error.png")
    print(text)
    print(f"wrote {out / 'model_error.md'} and {out / 'model_error.png'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
