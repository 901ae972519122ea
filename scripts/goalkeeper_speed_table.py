"""Shot speed against saves, from the results of ``sweeps/goalkeeper_speed.yaml``.

    python scripts/goalkeeper_speed_table.py RESULTS.jsonl [-o DIR]

Writes ``DIR/speed_vs_saves.md`` (a Markdown table) and ``DIR/speed_vs_saves.png`` (DIR: the
results file's folder by default; it is created if missing), and prints the table. Per speed:
shots, goals a perfect keeper could reach (``reachable``), saves, and saves of the reachable shots.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path


def table(rows: list[dict]) -> list[tuple[float, int, int, int, int]]:
    """(speed, shots, reachable, saved, saved among reachable) per shot speed, sorted by speed."""
    by_speed: dict[float, list[dict]] = defaultdict(list)
    for row in rows:
        if row.get("status") == "ok":
            by_speed[float(row["task.shot_speed"])].append(row)
    out = []
    for speed in sorted(by_speed):
        group = by_speed[speed]
        reach = [r for r in group if r["reachable"] == 1.0]
        out.append((speed, len(group), len(reach), sum(r["saved"] == 1.0 for r in group),
                    sum(r["saved"] == 1.0 for r in reach)))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path)
    parser.add_argument("-o", "--output", type=Path, default=None)
    args = parser.parse_args(argv)
    if not args.results.exists():
        print(f"{args.results}: no such results file (run the sweep first)", file=sys.stderr)
        return 2
    rows = [json.loads(line) for line in args.results.read_text().splitlines() if line.strip()]
    lines = table(rows)
    out = args.output or args.results.parent
    out.mkdir(parents=True, exist_ok=True)
    md = ["| shot speed [m/s] | shots | reachable | saved | saved / reachable |", "|---:|---:|---:|---:|---:|"]
    for speed, n, reach, saved, saved_reach in lines:
        rate = f"{saved_reach / reach:.0%}" if reach else "-"
        md.append(f"| {speed:g} | {n} | {reach} | {saved} | {saved_reach} ({rate}) |")
    text = "\n".join(md) + "\n"
    (out / "speed_vs_saves.md").write_text(text)
    print(text, end="")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    speeds = [row[0] for row in lines]
    fig, ax = plt.subplots(figsize=(6.4, 4.0), layout="constrained")
    ax.plot(speeds, [row[3] / row[1] for row in lines], "o-", label="saved / all shots")
    ax.plot(speeds, [row[4] / row[2] if row[2] else float("nan") for row in lines], "s-",
            label="saved / reachable shots")
    ax.plot(speeds, [row[2] / row[1] for row in lines], "^--", color="grey", label="reachable / all shots")
    ax.axhline(0.8, color="red", lw=0.8, ls=":", label="scenario bar (80% of reachable)")
    ax.set_xlabel("shot speed [m/s]")
    ax.set_ylabel("fraction of shots")
    ax.set_ylim(-0.05, 1.05)
    ax.grid(True, alpha=0.4)
    ax.legend(fontsize="small")
    ax.set_title("goalkeeper_shots: saves against shot speed")
    fig.savefig(out / "speed_vs_saves.png", dpi=120)
    print(f"wrote {out / 'speed_vs_saves.md'} and {out / 'speed_vs_saves.png'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
