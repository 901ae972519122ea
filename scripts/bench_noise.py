"""Measure the round-off noise that ``wmrsim bench`` must pass; write benchmarks/noise.json and NOISE.md.

Runs every case of the benchmark suite several times, each time as ``wmrsim bench --baseline FILE
--update-baseline`` (so each run is a file in the baseline format), and compares the runs with the
first one, metric by metric. The runs:

- ``reference``: this interpreter and install (usually the editable install of the clone), 1 worker;
- ``rerun``: the same again (same tree, same process setup);
- ``workers2``: the same with 2 worker processes;
- ``--python LABEL=INTERPRETER`` (repeatable): a fresh virtualenv made with INTERPRETER under the work
  folder, the clone installed into it with a plain (non-editable) ``pip install``, 1 worker;
- ``committed``: the committed benchmarks/baseline.json against the reference run (a baseline made
  by an earlier tree of the same code; an informational row: it also shows changes of floating-point
  operation order by refactors).

For each (scenario, case, metric) it records the largest absolute and relative difference over the
comparisons, with relative = |a - b| / max(|a|, |b|). The tolerances in benchmarks/tolerances.yaml are
set from this file (tests/test_bench.py checks that they cover it).

Usage (from the clone's root, ~2 min of CPU per run)::

    python scripts/bench_noise.py --python py311-installed=python3.11 --python py312-installed=python3.12
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
#: notes for NOISE.md when no --note is given
DEFAULT_NOTES = [
    "Python 3.10 could not be measured: mujoco 4.x, which wmrsim needs (mujoco>=4.0.1), requires Python >= 3.11 "
    "on PyPI (pip on 3.10.13: 'No matching distribution found for mujoco>=4.0.1'), so wmrsim cannot be installed "
    "on 3.10 at all although pyproject says requires-python >= 3.10. Python 3.12 (a non-editable install) stands "
    "in as the other interpreter version.",
]


def _run(cmd: list[str], *, cwd: Path) -> None:
    print("$", shlex.join(cmd), flush=True)
    subprocess.run(cmd, cwd=cwd, check=True)


def make_venv(interpreter: str, directory: Path) -> Path:
    """A virtualenv at ``directory`` with the clone installed non-editable; returns its python."""
    python = directory / "bin" / "python"
    if not python.exists():
        _run([interpreter, "-m", "venv", str(directory)], cwd=directory.parent)
        _run([str(python), "-m", "pip", "install", "-q", "--upgrade", "pip"], cwd=directory.parent)
    _run([str(python), "-m", "pip", "install", "-q", "--force-reinstall", "--no-deps", str(ROOT)], cwd=directory.parent)
    _run([str(python), "-m", "pip", "install", "-q", str(ROOT)], cwd=directory.parent)
    return python


def describe_install(python: str) -> dict[str, str]:
    code = ("import json, platform, wmrsim, numpy, mujoco; print(json.dumps({'python': platform.python_version(), "
            "'numpy': numpy.__version__, 'mujoco': mujoco.__version__, 'wmrsim_file': wmrsim.__file__}))")
    info = json.loads(subprocess.run([python, "-c", code], check=True, capture_output=True, text=True,
                                     cwd="/").stdout)
    info["install"] = "editable" if Path(info.pop("wmrsim_file")).is_relative_to(ROOT) else "non-editable"
    return info


def bench_run(python: str, out: Path, *, workers: int, scenarios: list[str], reuse: bool) -> float:
    """One full-suite run written as a baseline file; returns its wall time in s (0 when reused)."""
    if reuse and out.exists():
        return 0.0
    began = time.perf_counter()
    _run([python, "-m", "wmrsim.cli", "bench", *scenarios, "--baseline", str(out), "--update-baseline",
          "--workers", str(workers)], cwd=out.parent)
    return round(time.perf_counter() - began, 1)


def _difference(a: Any, b: Any) -> tuple[float, float] | None:
    """(absolute, relative) difference of two metric values; None when exactly one has no value."""
    if a is None and b is None:
        return 0.0, 0.0
    if a is None or b is None:
        return None
    delta = abs(float(a) - float(b))
    scale = max(abs(float(a)), abs(float(b)))
    return delta, (delta / scale if scale > 0 else 0.0)


def compare(ref: dict[str, Any], other: dict[str, Any]) -> dict[tuple[str, int, str], tuple[float, float] | None]:
    """Differences of every metric that both files hold; outcome flips are recorded under 'passed'/'status'."""
    found: dict[tuple[str, int, str], tuple[float, float] | None] = {}
    for name, entry in ref["scenarios"].items():
        cases = other["scenarios"].get(name, {}).get("cases", [])
        for i, (a, b) in enumerate(zip(entry["cases"], cases)):
            for key in ("passed", "status"):
                found[(name, i, key)] = (0.0, 0.0) if a[key] == b[key] else None
            for metric, value in a["metrics"].items():
                if metric in b["metrics"]:
                    found[(name, i, metric)] = _difference(value, b["metrics"][metric])
    return found


def _g(x: float) -> str:
    return "0" if x == 0 else f"{x:.2g}"


def tolerance_rows(noise: dict[str, Any]) -> list[str]:
    """The tolerances in force (benchmarks/tolerances.yaml) against the noise: the smallest margin
    allowed / measured over all cases of each metric (inf where nothing moved)."""
    from wmrsim.bench import Tolerances

    tolerances = Tolerances.load(ROOT / "benchmarks" / "tolerances.yaml")
    margins: dict[str, float] = {}
    for e in noise["entries"]:
        if e["metric"] in ("passed", "status") or e["value"] is None:
            continue
        allowed = tolerances.get(e["scenario"], e["metric"]).allowed(e["value"])
        ratio = allowed / e["max_abs"] if e["max_abs"] > 0 else math.inf
        margins[e["metric"]] = min(margins.get(e["metric"], math.inf), ratio)
    rows = ["| metric | rel | abs | largest noise abs / rel | smallest margin (allowed / noise) |",
            "|---|---|---|---|---|"]
    for metric, per in noise["metrics"].items():
        if metric in ("passed", "status"):
            continue
        tol = tolerances.get("", metric)
        margin = margins.get(metric, math.inf)
        rows.append(f"| {metric} | {tol.rel:g} | {tol.abs:g} | {_g(per['max_abs'])} / {_g(per['max_rel'])} | "
                    f"{'no noise' if margin == math.inf else f'{margin:.2g}'} |")
    return rows


def write_markdown(noise: dict[str, Any], path: Path) -> None:
    runs, comparisons = noise["runs"], noise["comparisons"]
    lines = [
        "# Round-off noise of the regression benchmark",
        "",
        f"Made by `{noise['command']}` on {noise['date']} (`scripts/bench_noise.py`; the numbers are in",
        "`noise.json`). Each run is every case of the benchmark suite, written in the baseline format; each",
        "comparison is one run against the reference run. Relative difference = |a - b| / max(|a|, |b|).",
        "",
        "| run | python | numpy | mujoco | install | workers | wall time [s] |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, r in runs.items():
        lines.append(f"| {label} | {r['python']} | {r['numpy']} | {r['mujoco']} | {r['install']} | {r['workers']} | "
                     f"{r['wall_time_s']} |")
    lines += ["", "Largest difference of each metric over all cases, per comparison (abs in the metric's unit):", ""]
    names = list(comparisons)
    lines.append("| metric | " + " | ".join(f"{n} abs / rel" for n in names) + " |")
    lines.append("|---|" + "---|" * len(names))
    for metric, per in noise["metrics"].items():
        cells = []
        for n in names:
            d = per["by"].get(n)
            cells.append("outcome changed" if d is None else f"{_g(d['abs'])} / {_g(d['rel'])}")
        lines.append(f"| {metric} | " + " | ".join(cells) + " |")
    lines += ["", "Outcome (passed, status) flips: " + (", ".join(
        f"{e['scenario']} case {e['case']} {e['metric']}" for e in noise["entries"] if e["outcome_changed"]) or "none"),
        ""]
    lines += ["## Tolerances in force", "",
              "From `benchmarks/tolerances.yaml` (where each value is explained); a metric regresses when it is",
              "worse than the baseline by more than abs + rel * |baseline|. The margin is the smallest, over all",
              "cases, of the allowed change over the measured noise of that case.", "", *tolerance_rows(noise)]
    lines += ["", "## Notes", "", *[f"- {note}" for note in noise["notes"]], ""]
    path.write_text("\n".join(lines))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", help="scenario names (default: the benchmark suite)")
    parser.add_argument("--python", action="append", default=[], metavar="LABEL=INTERPRETER",
                        help="also run in a fresh non-editable virtualenv made with INTERPRETER (repeatable)")
    parser.add_argument("--work", type=Path, default=Path("/tmp/wmrsim-noise"), help="runs and venvs (default %(default)s)")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks", help="where noise.json and NOISE.md go")
    parser.add_argument("--reuse", action="store_true", help="reuse run files already in --work")
    parser.add_argument("--note", action="append", default=[], help="a line for NOISE.md (repeatable)")
    parser.add_argument("--markdown-only", action="store_true",
                        help="only rewrite NOISE.md from the existing noise.json (after editing the tolerances)")
    args = parser.parse_args()
    if args.markdown_only:
        write_markdown(json.loads((args.out / "noise.json").read_text()), args.out / "NOISE.md")
        print(f"wrote {args.out / 'NOISE.md'}")
        return 0
    args.work.mkdir(parents=True, exist_ok=True)
    args.out.mkdir(parents=True, exist_ok=True)

    plans = [("reference", sys.executable, 1), ("rerun", sys.executable, 1), ("workers2", sys.executable, 2)]
    for item in args.python:
        label, sep, interpreter = item.partition("=")
        if not sep:
            parser.error(f"--python: expected LABEL=INTERPRETER, got {item!r}")
        plans.append((label, str(make_venv(interpreter, args.work / f"venv-{label}")), 1))

    runs: dict[str, dict[str, Any]] = {}
    data: dict[str, dict[str, Any]] = {}
    for label, python, workers in plans:
        out = args.work / f"{label}.json"
        wall = bench_run(python, out, workers=workers, scenarios=args.scenarios, reuse=args.reuse)
        runs[label] = {**describe_install(python), "workers": workers, "wall_time_s": wall}
        data[label] = json.loads(out.read_text())
    committed = ROOT / "benchmarks" / "baseline.json"
    comparisons = {label: ["reference", label] for label in runs if label != "reference"}
    if committed.exists():
        data["committed"] = json.loads(committed.read_text())
        comparisons["committed"] = ["reference", "committed"]

    entries: dict[tuple[str, int, str], dict[str, Any]] = {}
    for name, (a, b) in comparisons.items():
        for key, diff in compare(data[a], data[b]).items():
            value = data["reference"]["scenarios"][key[0]]["cases"][key[1]]["metrics"].get(key[2])
            entry = entries.setdefault(key, {"scenario": key[0], "case": key[1], "metric": key[2], "value": value,
                                             "max_abs": 0.0, "max_rel": 0.0, "outcome_changed": False, "by": {}})
            if diff is None:
                entry["outcome_changed"] = True
                entry["by"][name] = None
                continue
            entry["by"][name] = {"abs": diff[0], "rel": diff[1]}
            entry["max_abs"], entry["max_rel"] = max(entry["max_abs"], diff[0]), max(entry["max_rel"], diff[1])

    metrics: dict[str, dict[str, Any]] = {}
    for e in entries.values():
        m = metrics.setdefault(e["metric"], {"max_abs": 0.0, "max_rel": 0.0, "at_abs": None, "at_rel": None,
                                             "outcome_changed": False, "by": {}})
        m["outcome_changed"] |= e["outcome_changed"]
        where = f"{e['scenario']} case {e['case']} (value {e['value']!r})"
        if e["max_abs"] > m["max_abs"]:
            m["max_abs"], m["at_abs"] = e["max_abs"], where
        if e["max_rel"] > m["max_rel"]:
            m["max_rel"], m["at_rel"] = e["max_rel"], where
        for name, d in e["by"].items():
            old = m["by"].get(name, {"abs": 0.0, "rel": 0.0})
            m["by"][name] = None if d is None or old is None else {"abs": max(old["abs"], d["abs"]),
                                                                   "rel": max(old["rel"], d["rel"])}
    finite = all(math.isfinite(e["max_abs"]) for e in entries.values())
    noise = {
        "command": shlex.join(["python", "scripts/bench_noise.py", *sys.argv[1:]]),
        "date": time.strftime("%Y-%m-%d", time.gmtime()),
        "runs": runs,
        "comparisons": comparisons,
        "notes": args.note or DEFAULT_NOTES,
        "metrics": dict(sorted(metrics.items())),
        "entries": sorted(entries.values(), key=lambda e: (e["scenario"], e["case"], e["metric"])),
    }
    assert finite
    (args.out / "noise.json").write_text(json.dumps(noise, indent=1, allow_nan=False) + "\n")
    write_markdown(noise, args.out / "NOISE.md")
    print(f"wrote {args.out / 'noise.json'} and {args.out / 'NOISE.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
