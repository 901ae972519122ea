"""How much of a score is numerics: the scenario at h, h/2, h/4, ... with its rates held fixed.

The physics step h (``timestep``) is refined while the inner loop's rate and the control period
stay as the scenario sets them (DESIGN.md "Rates and numerics"), so the controllers issue the same
kind of commands at the same instants and only the integration of the physics changes. For each
scored metric and for ``kinematic_deviation`` the values v_0 (at h), v_1 (h/2), ... give:

- the observed order p = log2(|d_k| / |d_{k+1}|) of the last two differences d_k = v_k - v_{k+1};
- Richardson's estimate of the limit, v* = v_last - d_last / (2^p - 1), and the numerical error of
  the value at h, |v_0 - v*| (Richardson 1911; Roache, *Verification and Validation in
  Computational Science and Engineering*, 1998, ch. 5);
- where the differences are below the unit's physical resolution (``tolerances.yaml``: floors), the
  value is converged to round-off; where they do not shrink (not yet in the asymptotic range, or a
  chaotic metric), the error is taken as twice the largest difference, and no order is given.

A scored metric is **converged** when its error is below 10% of the margin to its threshold, and
**clear of numerics** (what ``wmrsim converge`` exits 0 on) when the margin is at least 3x the
error; an unscored metric is converged when its error is below 10% of its value. Where it is not,
the step that would converge it is estimated from the order (1 where none was observed).
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import hashlib
import json
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Sequence

from wmrsim.metrics import METRICS
from wmrsim.runner import aggregate
from wmrsim.scenario import Scenario, Threshold, load_scenario

#: the study of the bundled suite, in benchmarks/ (shipped as package data)
RECORD_FILE = "convergence.json"
#: refreshes the committed study (from the clone's root)
UPDATE_COMMAND = "wmrsim converge --output benchmarks/convergence.json"
#: metrics reported even when unscored (DESIGN.md "Metrics": what the dynamics cost)
ALWAYS = ("kinematic_deviation",)
#: a scored metric is converged when its numerical error is below this share of its margin
CONVERGED_SHARE = 0.1
#: ... and clear of numerics when its margin is at least this many times its numerical error
CLEAR_FACTOR = 3.0


@dataclass
class MetricConvergence:
    """One metric across the refinement levels: its values, numerical error at h and verdict."""

    name: str
    unit: str
    values: list[float | None]
    error: float | None = None
    order: float | None = None
    limit: float | None = None
    bound: Threshold | None = None
    margin: float | None = None
    converged: bool = False
    clear: bool | None = None
    needed_timestep: float | None = None
    note: str = ""

    @property
    def verdict(self) -> str:
        if self.error is None:
            return "no value"
        if self.converged:
            return "converged"
        return f"needs h <= {self.needed_timestep:.3g} s" if self.needed_timestep else "not converged"

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"unit": self.unit, "values": self.values, "error": self.error, "order": self.order,
                               "limit": self.limit, "verdict": self.verdict, "converged": self.converged}
        if self.bound is not None:
            out.update(bound={k: v for k, v in (("max", self.bound.max), ("min", self.bound.min)) if v is not None},
                       margin=self.margin, clear=self.clear)
        if self.needed_timestep is not None:
            out["needed_timestep"] = self.needed_timestep
        if self.note:
            out["note"] = self.note
        return out


@dataclass
class ScenarioConvergence:
    """One scenario's convergence study: its steps, its rates and every metric's verdict."""

    scenario: str
    timesteps: list[float]
    rates: dict[str, Any]
    metrics: dict[str, MetricConvergence] = field(default_factory=dict)
    diverged: list[str] = field(default_factory=list)

    @property
    def clear(self) -> bool:
        """Every scored threshold stands at least CLEAR_FACTOR x its numerical error from the value."""
        return not self.diverged and all(m.clear for m in self.metrics.values() if m.bound is not None)

    #: :func:`fingerprint` of the scenario studied
    fingerprint: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"fingerprint": self.fingerprint, "timesteps": self.timesteps, "rates": self.rates,
                "clear": self.clear, "diverged": self.diverged,
                "metrics": {name: m.to_dict() for name, m in self.metrics.items()}}


def fingerprint(scenario: Scenario) -> str:
    """A digest of the scenario's mapping (after ``--set``): a recorded study applies to a run only
    when the run's scenario has the same one."""
    text = json.dumps(scenario.raw, sort_keys=True, default=str, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def installed_record() -> Path:
    """The convergence study of the bundled suite shipped with wmrsim (benchmarks/convergence.json)."""
    return Path(str(resources.files("wmrsim.benchmarks").joinpath(RECORD_FILE)))


@functools.cache
def _record(path: str) -> dict[str, Any]:
    try:
        return json.loads(Path(path).read_text(encoding="utf-8")).get("scenarios", {})
    except (OSError, ValueError):
        return {}


def recorded_study(name: str, path: Path | None = None) -> dict[str, Any] | None:
    """The recorded study of scenario ``name`` (the shipped one by default), or None."""
    return _record(str(path or installed_record())).get(name)


def recorded_errors(scenario: Scenario, path: Path | None = None) -> dict[str, float] | None:
    """The numerical error [metric unit] of each metric of the scenario at its own step, from the
    shipped study (``wmrsim converge``), where the study ran this very scenario; None otherwise."""
    entry = recorded_study(scenario.name, path)
    if entry is None or entry.get("fingerprint") != fingerprint(scenario):
        return None
    return {name: m["error"] for name, m in entry["metrics"].items() if m.get("error") is not None}


def estimate(values: Sequence[float], *, floor: float = 0.0) -> tuple[float, float | None, float | None, str]:
    """(error of values[0], observed order, Richardson limit, note) from values at h, h/2, h/4, ...

    ``floor`` [the metric's unit]: differences at or below it are round-off."""
    diffs = [a - b for a, b in zip(values, values[1:])]
    if not diffs:
        raise ValueError("at least two levels are needed")
    if all(abs(d) <= floor for d in diffs):
        return max(abs(d) for d in diffs), None, values[-1], "round-off"
    if len(diffs) >= 2:
        d0, d1 = diffs[-2], diffs[-1]
        if d0 * d1 > 0 and abs(d0) > abs(d1):
            order = math.log2(abs(d0) / abs(d1))
            limit = values[-1] - d1 / (2.0 ** order - 1.0)
            return abs(values[0] - limit), order, limit, ""
    return 2.0 * max(abs(d) for d in diffs), None, None, "not in the asymptotic range (the differences do not shrink)"


def study(scenario: Scenario, results: Sequence[Any], *, floors: dict[str, float] | None = None) -> ScenarioConvergence:
    """The convergence of ``scenario`` from its Results at h, h/2, ... (``runner.Result`` each)."""
    h = scenario.timestep
    out = ScenarioConvergence(scenario.name, [h / 2 ** k for k in range(len(results))], scenario.rates,
                              fingerprint=fingerprint(scenario))
    for k, result in enumerate(results):
        bad = [f"case {i}" for i, c in enumerate(result.cases) if c.status != "ok"]
        if bad:
            out.diverged.append(f"h = {out.timesteps[k]:g} s: {', '.join(bad)} diverged")
    names = list(scenario.score) + [m for m in ALWAYS if m in results[0].metrics and m not in scenario.score]
    for name in names:
        unit = METRICS.get(name).unit if name in METRICS else ""
        values = [r.metrics.get(name) for r in results]
        entry = MetricConvergence(name, unit, values, bound=scenario.score.get(name))
        out.metrics[name] = entry
        if any(v is None or not math.isfinite(v) for v in values):
            entry.note = "no value at some level"
            entry.clear = False if entry.bound is not None else None
            continue
        entry.error, entry.order, entry.limit, entry.note = estimate(values, floor=(floors or {}).get(unit, 0.0))
        v0, bound = values[0], entry.bound
        if bound is not None:
            margins = [m for m in ((bound.max - v0) if bound.max is not None else None,
                                   (v0 - bound.min) if bound.min is not None else None) if m is not None]
            entry.margin = min(margins)
            room = abs(entry.margin)
            entry.clear = entry.margin >= CLEAR_FACTOR * entry.error
        else:
            room = abs(v0)
        entry.converged = entry.error <= CONVERGED_SHARE * room or entry.note == "round-off"
        if not entry.converged and entry.error > 0 and room > 0:
            entry.needed_timestep = h * (CONVERGED_SHARE * room / entry.error) ** (1.0 / (entry.order or 1.0))
    return out


def refine(scenario: Scenario, levels: int, overrides: Sequence[str] = (),
           per_level: Callable[[Scenario, int], list[str]] | None = None) -> list[Scenario]:
    """The scenario at h, h/2, ..., h/2^(levels-1): only ``timestep`` changes (rates stay).
    ``per_level(scenario, k)``: more overrides for level k >= 1 (a study of another design)."""
    if levels < 2:
        raise ValueError(f"--levels: got {levels}: at least 2 levels are needed (3 to measure an order)")
    source = scenario.source if not scenario.source.startswith("<") else copy.deepcopy(scenario.raw)
    out = [scenario]
    for k in range(1, levels):
        # the rate pinned: a default one would follow a step longer than its period
        pinned = [f"timestep={scenario.timestep / 2 ** k!r}", f"inner_loop.rate={scenario.inner_rate!r}"]
        extra = per_level(scenario, k) if per_level is not None else []
        out.append(load_scenario(source, overrides=[*overrides, *pinned, *extra]))
    return out


def converge(scenarios: Sequence[Scenario], *, levels: int = 3, overrides: Sequence[str] = (), workers: int = 1,
             floors: dict[str, float] | None = None, progress: Callable[[int, int], None] | None = None,
             per_level: Callable[[Scenario, int], list[str]] | None = None) -> list[ScenarioConvergence]:
    """Run every scenario at ``levels`` steps (all cases, on ``workers`` processes) and study each
    (``per_level``: see :func:`refine`)."""
    from wmrsim.bench import run_cases

    ladders = {s.name: refine(s, levels, overrides, per_level) for s in scenarios}
    tagged = {}
    jobs = []
    for name, ladder in ladders.items():
        for k, level in enumerate(ladder):
            copy = level if k == 0 else _renamed(level, f"{name}@{k}")
            tagged[(name, k)] = copy
            jobs.extend((copy, i) for i in range(len(copy.starts)))
    done = run_cases(jobs, workers=workers, progress=progress)
    studies = []
    for s in scenarios:
        results = []
        for k in range(levels):
            level = tagged[(s.name, k)]
            cases = [done[(level.name, i)] for i in range(len(level.starts))]
            results.append(aggregate(level, cases, wall_time_s=sum(c.wall_time_s for c in cases)))
        studies.append(study(s, results, floors=floors))
    return studies


def _renamed(scenario: Scenario, name: str) -> Scenario:
    """The scenario under another name (each level's cases are keyed by scenario name)."""
    return dataclasses.replace(scenario, name=name)


def format_study(s: ScenarioConvergence) -> str:
    """The study as a table (one line per metric)."""
    rates = s.rates
    head = (f"{s.scenario}: h = {', '.join(f'{h * 1e3:g}' for h in s.timesteps)} ms; inner loop "
            f"{rates['inner_rate']:g} Hz, control period {rates['control_period'] * 1e3:g} ms, {rates['integrator']}")
    lines = [head]
    widths = (26, 7, 12, 11, 6, 12, 11)
    header = ("metric", "unit", "value at h", "error", "order", "bound", "margin/err")
    lines.append("  " + "".join(f"{c:<{w}}" for c, w in zip(header, widths)) + "verdict")
    for name, m in s.metrics.items():
        value = "-" if m.values[0] is None else f"{m.values[0]:.4g}"
        error = "-" if m.error is None else f"{m.error:.2g}"
        order = "-" if m.order is None else f"{m.order:.2f}"
        if m.bound is None:
            bound = "-"
        else:
            bound = " ".join(f"{k} {v:g}" for k, v in (("max", m.bound.max), ("min", m.bound.min)) if v is not None)
        ratio = "-" if m.margin is None or not m.error else f"{m.margin / m.error:.3g}"
        if m.margin is not None and m.error == 0:
            ratio = "inf"
        verdict = m.verdict + ("" if m.clear is not False else f" (margin under {CLEAR_FACTOR:g}x the error)")
        cells = (name, m.unit or "-", value, error, order, bound, ratio)
        lines.append("  " + "".join(f"{c:<{w}}" for c, w in zip(cells, widths)) + verdict)
    for problem in s.diverged:
        lines.append(f"  diverged: {problem}")
    return "\n".join(lines)


def to_json(studies: Sequence[ScenarioConvergence], *, levels: int, overrides: Sequence[str] = ()) -> dict[str, Any]:
    """The studies as the JSON that ``wmrsim converge --json`` prints (benchmarks/convergence.json)."""
    from wmrsim.bench import environment

    return {"levels": levels, "overrides": list(overrides), "environment": environment(),
            "clear_factor": CLEAR_FACTOR, "converged_share": CONVERGED_SHARE,
            "scenarios": {s.scenario: s.to_dict() for s in studies}}


def compare(studies: Sequence[ScenarioConvergence], record: dict[str, Any]) -> list[str]:
    """Each change of verdict against a recorded study (``--compare FILE``): a metric that is no
    longer converged or clear of numerics, or is now; a scenario the record lacks."""
    out = []
    scenarios = record.get("scenarios", {})
    for s in studies:
        old = scenarios.get(s.scenario)
        if old is None:
            out.append(f"NEW: {s.scenario}: not in the record")
            continue
        for name, m in s.metrics.items():
            before = old["metrics"].get(name)
            if before is None:
                out.append(f"NEW: {s.scenario}: {name}: {m.verdict}")
                continue
            if before.get("clear") is not None and m.clear is not None and before["clear"] != m.clear:
                kind = "REGRESSION" if before["clear"] else "IMPROVEMENT"
                out.append(f"{kind}: {s.scenario}: {name}: margin {'no longer' if before['clear'] else 'now'} at "
                           f"least {CLEAR_FACTOR:g}x its numerical error ({m.verdict})")
            elif before.get("converged") != m.converged:
                out.append(f"CHANGED: {s.scenario}: {name}: {before.get('verdict')} -> {m.verdict}")
    return out
