"""A static HTML report: per scenario a metrics table per case with its verdict, the scenario's
aggregates apart from the cases (``wmrsim.verdicts``), its plots and videos.

One self-contained page (inline CSS, no script, no server): plots and videos are referenced by
paths relative to the page, so it opens from disk as long as the files stay beside it.
``wmrsim run --output DIR --report`` writes ``DIR/report.html`` for one scenario; the benchmark
calls :func:`write_report` with one :class:`ReportEntry` per scenario.
"""

from __future__ import annotations

import html
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from urllib.parse import quote

from wmrsim import verdicts
from wmrsim.metrics import METRICS
from wmrsim.io import atomic_write_text
from wmrsim.plots import PLOT_FILES
from wmrsim.recorded import case_file
from wmrsim.render import VIDEO_SUFFIXES

REPORT_FILE = "report.html"


@dataclass
class ReportEntry:
    """One scenario in a report: its result JSON, scoring thresholds, plot files, videos by case."""

    result: dict[str, Any]
    score: dict[str, dict[str, float]] = field(default_factory=dict)
    description: str = ""
    plots: list[Path] = field(default_factory=list)
    videos: dict[int, Path] = field(default_factory=dict)
    #: the scenario (optional): its cases' labels (the goalkeeper's shots) and outcomes (SAVED, GOAL)
    scenario: Any = None


def entry_from_dir(directory: str | Path) -> ReportEntry:
    """A report entry for a ``wmrsim run --output DIR`` directory: its result, the plots and
    ``case_<i>.mp4`` / ``case_<i>.gif`` videos found there, and the score of its scenario.yaml."""
    from wmrsim.recorded import read_run

    run = read_run(directory)
    directory = Path(directory)
    videos = {}
    for i in range(len(run.result["cases"])):
        for suffix in VIDEO_SUFFIXES:
            if (directory / case_file(i, suffix)).is_file():
                videos[i] = directory / case_file(i, suffix)
                break
    score = {name: {k: v for k, v in (("max", b.max), ("min", b.min)) if v is not None}
             for name, b in run.scenario.score.items()}
    return ReportEntry(result=run.result, score=score, description=run.scenario.description,
                       plots=[directory / name for name in PLOT_FILES if (directory / name).is_file()],
                       videos=videos, scenario=run.scenario)


def _fmt(value: Any) -> str:
    if value is None:
        return "never"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)):
        return f"{value:.4g}"
    return str(value)


def _href(path: Path, page_dir: Path) -> str:
    return quote(Path(os.path.relpath(Path(path).resolve(), page_dir.resolve())).as_posix())


def _bound(bound: dict[str, float]) -> str:
    parts = []
    if "max" in bound:
        parts.append(f"&le; {bound['max']:.4g}")
    if "min" in bound:
        parts.append(f"&ge; {bound['min']:.4g}")
    return " and ".join(parts)


def _passes(value: float | None, bound: dict[str, float]) -> bool:
    if value is None:
        return False
    return value <= bound.get("max", float("inf")) and value >= bound.get("min", float("-inf"))


def case_verdicts(entry: ReportEntry) -> list[str]:
    """Each case's own verdict (``wmrsim.verdicts``): with the entry's scenario, the task's outcome
    (SAVED, GOAL) where it has one; never ``pass`` for a case that no per-case bound scores."""
    cases = entry.result["cases"]
    outcomes = verdicts.case_outcomes(entry.scenario, cases) if entry.scenario is not None else [None] * len(cases)
    return [verdicts.case_verdict(case, entry.score, outcome) for case, outcome in zip(cases, outcomes)]


def _metrics_table(entry: ReportEntry) -> str:
    result = entry.result
    per_case = verdicts.per_case_bounds(entry.score)
    names = [n for n in per_case if n in result["metrics"]]
    names += [n for n in result["metrics"] if n not in names]
    labels = verdicts.case_labels(entry.scenario) if entry.scenario is not None else None
    head = ["<th>case</th>", *([f"<th>{html.escape(labels[0])}</th>"] if labels else []),
            "<th>start (x, y, &theta;)</th><th>status</th><th>verdict</th>"]
    for name in names:
        unit = METRICS.get(name).unit if name in METRICS else ""
        bound = ""
        if name in entry.score:
            bound = (f"<br><span class=bound>pass {_bound(entry.score[name])}</span>" if name in per_case
                     else "<br><span class=bound>scored on the aggregate (below)</span>")
        head.append(f"<th>{html.escape(name)}<br><span class=unit>[{html.escape(unit)}]</span>{bound}</th>")
    rows = []
    for i, (case, verdict) in enumerate(zip(result["cases"], case_verdicts(entry))):
        start = ", ".join(f"{v:.3g}" for v in case["start"])
        status = html.escape(case["status"])
        if case["status"] != "ok":
            status += f" at {case.get('time', 0.0):.3f} s: {html.escape(str(case.get('reason', '')))}"
        label = [f"<td>{html.escape(labels[1][i])}</td>"] if labels and i < len(labels[1]) else []
        cells = [f"<td>{i}</td>", *label, f"<td>({start})</td><td>{status}</td>", _verdict_cell(verdict)]
        for name in names:
            value = case["metrics"].get(name)
            cls = ""
            if name in per_case:
                cls = " class=pass" if _passes(value, entry.score[name]) else " class=fail"
            shown = "-" if value is None and verdicts.has_own_aggregate(name) else _fmt(value)
            cells.append(f"<td{cls}>{shown}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    worst_verdict = ("pass" if all(c["passed"] for c in result["cases"]) else verdicts.FAIL) if per_case else ""
    worst = [f"<td colspan={4 if labels else 3}>worst case</td>", _verdict_cell(worst_verdict)]
    worst += ["<td></td>" if verdicts.has_own_aggregate(name) else f"<td>{_fmt(result['metrics'].get(name))}</td>"
              for name in names]
    rows.append("<tr class=worst>" + "".join(worst) + "</tr>")
    # a wide table scrolls inside its box instead of widening the page
    table = ("<div class=scroll><table class=metrics><thead><tr>" + "".join(head) + "</tr></thead><tbody>"
             + "".join(rows) + "</tbody></table></div>")
    return table + _aggregate_table(entry)


def _aggregate_table(entry: ReportEntry) -> str:
    """The scenario's aggregates over its cases (rates), each with what it counts and, if scored, its
    bound and PASS/FAIL: the scenario's verdict on them, apart from the cases'."""
    lines = verdicts.aggregate_lines(entry.result, entry.score)
    if not lines:
        return ""
    rows = []
    for line in lines:
        value = _fmt(line.value) + (f" {html.escape(line.unit)}" if line.unit and line.value is not None else "")
        bound = _bound(entry.score[line.name]) if line.scored else "not scored"
        verdict = _verdict(line.passed) if line.scored else "<td>-</td>"
        rows.append(f"<tr><td>{html.escape(line.name)}</td><td>{value}</td><td>{html.escape(line.counted)}</td>"
                    f"<td>{bound}</td>{verdict}</tr>")
    heading = html.escape(verdicts.aggregate_heading(entry.result, lines).rstrip(":"))
    return (f"<h3>{heading}</h3><table class=aggregate><thead><tr><th>aggregate</th><th>value</th><th>counts</th>"
            "<th>bound</th><th>verdict</th></tr></thead><tbody>" + "".join(rows) + "</tbody></table>")


def _verdict(passed: bool) -> str:
    return "<td class=pass>PASS</td>" if passed else "<td class=fail>FAIL</td>"


def _verdict_cell(verdict: str) -> str:
    """A case's verdict: PASS (green), FAIL or DIVERGED (red), or the outcome word / ``-`` as it is."""
    if verdict == verdicts.PASS:
        return "<td class=pass>PASS</td>"
    if verdict in (verdicts.FAIL, verdicts.DIVERGED):
        return f"<td class=fail>{verdict}</td>"
    return f"<td class=outcome>{html.escape(verdict)}</td>"


def _section(entry: ReportEntry, index: int, page_dir: Path) -> str:
    r = entry.result
    parts = [
        f"<section id=scenario-{index}><h2>{html.escape(r['scenario'])} "
        f"<span class={'pass' if r['passed'] else 'fail'}>{'PASS' if r['passed'] else 'FAIL'}</span></h2>",
        f"<p class=meta>robot {html.escape(r['robot'])} &middot; plant {html.escape(r['plant'])} &middot; "
        f"controller {html.escape(r['controller'])} &middot; {len(r['cases'])} case(s) &middot; "
        f"{r['sim_steps']} {'integration steps (kinematic plant)' if r['plant'] == 'kinematic' else 'physics steps'} "
        f"in {r['wall_time_s']:.2f} s</p>",
    ]
    if entry.description:
        parts.append(f"<p>{html.escape(entry.description)}</p>")
    parts.append(_metrics_table(entry))
    if entry.plots:
        parts.append("<h3>Plots</h3><div class=plots>")
        for plot in entry.plots:
            href = _href(plot, page_dir)
            parts.append(f"<a href=\"{href}\"><img src=\"{href}\" alt=\"{html.escape(Path(plot).stem)}\"></a>")
        parts.append("</div>")
    if entry.videos:
        parts.append("<h3>Video</h3><div class=videos>")
        said = case_verdicts(entry)
        labels = verdicts.case_labels(entry.scenario) if entry.scenario is not None else None
        for case, video in sorted(entry.videos.items()):
            href = _href(video, page_dir)
            words = [labels[1][case]] if labels and case < len(labels[1]) else []
            words += [said[case]] if case < len(said) and said[case] != verdicts.NOT_SCORED else []
            name = html.escape(" ".join([f"case {case}", *words]))
            if Path(video).suffix.lower() == ".gif":
                media = f"<img src=\"{href}\" alt=\"case {case}\">"
            else:
                media = f"<video src=\"{href}\" controls loop muted preload=metadata></video>"
            parts.append(f"<figure>{media}<figcaption>{name} &middot; <a href=\"{href}\">"
                         f"{html.escape(Path(video).name)}</a></figcaption></figure>")
        parts.append("</div>")
    parts.append("</section>")
    return "\n".join(parts)


_CSS = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1400px; color: #222; padding: 0 1em; }
h1 { margin-bottom: 0.2em; } h2 { border-bottom: 2px solid #ccc; padding-bottom: 0.2em; margin-top: 1.8em; }
.meta { color: #555; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.6em 0; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: right; vertical-align: top; }
th { background: #f2f2f2; } td:nth-child(-n+3) { text-align: left; }
.unit, .bound { font-weight: normal; color: #666; font-size: 0.9em; }
.pass { color: #11661f; background: #e4f5e6; } .fail { color: #9b1111; background: #fbe3e3; }
h2 .pass, h2 .fail { font-size: 0.6em; padding: 0.1em 0.4em; border-radius: 0.3em; vertical-align: middle; }
tr.worst td { font-weight: bold; border-top: 2px solid #999; }
.outcome { font-weight: bold; } table.aggregate td:first-child { text-align: left; }
.plots { display: grid; grid-template-columns: repeat(auto-fill, minmax(480px, 1fr)); gap: 0.8em; }
.plots img { width: 100%; border: 1px solid #ddd; }
.scroll { overflow-x: auto; max-width: 100%; }
.videos { display: flex; flex-wrap: wrap; gap: 1em; } figure { margin: 0; }
video, .videos img { max-width: 640px; width: 100%; border: 1px solid #ddd; }
"""


def write_report(
    entries: Sequence[ReportEntry],
    directory: str | Path,
    *,
    title: str = "wmrsim report",
    filename: str = REPORT_FILE,
) -> Path:
    """Write ``directory/filename``: a summary table (several scenarios) and one section per entry."""
    page_dir = Path(directory)
    page_dir.mkdir(parents=True, exist_ok=True)
    body = [f"<h1>{html.escape(title)}</h1>"]
    if len(entries) > 1:
        rows = "".join(
            f"<tr><td><a href=\"#scenario-{i}\">{html.escape(e.result['scenario'])}</a></td>"
            f"<td>{html.escape(e.result['controller'])}</td><td>{html.escape(e.result['plant'])}</td>"
            f"<td>{html.escape(verdicts.tally(case_verdicts(e)))} (of {len(e.result['cases'])})</td>"
            f"{_verdict(e.result['passed'])}</tr>"
            for i, e in enumerate(entries))
        passed = sum(e.result["passed"] for e in entries)
        body.append(f"<p>{passed} of {len(entries)} scenarios passed.</p>"
                    "<table class=summary><thead><tr><th>scenario</th><th>controller</th><th>plant</th>"
                    f"<th>cases (each one's own verdict)</th><th>verdict</th></tr></thead><tbody>{rows}</tbody></table>")
    body += [_section(entry, i, page_dir) for i, entry in enumerate(entries)]
    page = ("<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8>"
            f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")
    path = page_dir / filename
    atomic_write_text(path, page)
    return path

