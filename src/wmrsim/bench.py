"""Regression benchmark: run the ``benchmark``-tagged scenarios and compare with a committed baseline.

Every (scenario, case) pair runs as its own task on a process pool. Each metric of each case is
compared with the baseline (by default the one installed with this version of wmrsim, the
clone's ``benchmarks/baseline.json``): it regresses when it is worse than the baseline by more than
``abs + rel * |baseline|`` (per-metric tolerances, :class:`Tolerances`, set from the measured
round-off noise in ``benchmarks/NOISE.md``), where "worse" follows the metric's direction (lower,
higher, or none: then a change either way beyond the tolerance regresses) and None (never settled)
is the worst value of all.
A case that passed its score and now fails, or ran and now diverges, regresses too. Improvements
are reported and never fail. The controller's compute time (``wmrsim.compute_time``: wall-clock
figures of this machine) is recorded per scenario in the report and never compared.

Quick mode runs, of each scenario, only the cases :func:`quick_cases` picks (the first and the last
start pose). The baseline stores every case, so the quick suite compares against the same baseline.
"""

from __future__ import annotations

import dataclasses
import json
import math
import platform
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from wmrsim import compute_time, tables
from wmrsim.io import atomic_write_text
from wmrsim.metrics import METRICS
from wmrsim.resources import scenario_dir
from wmrsim.runner import CaseResult, aggregate, run_case
from wmrsim.scenario import Scenario, bundled_scenarios, load_scenario, load_yaml
from wmrsim.scenario import pydantic_problems  # the same error wording as scenario files
from wmrsim.throughput import Throughput, raw_steps_per_second
from wmrsim.throughput import warning as throughput_warning

BASELINE_FORMAT = 1
#: the command that regenerates the committed baseline, run from the clone's root
UPDATE_COMMAND = "wmrsim bench --baseline benchmarks/baseline.json --update-baseline"
#: cases per scenario in quick mode
QUICK_CASES = 2
#: tolerance used where the tolerance file sets no default (the committed file's default)
DEFAULT_REL, DEFAULT_ABS = 1e-3, 1e-12


class BenchError(ValueError):
    """Bad benchmark input (a missing or malformed baseline or tolerance file): exit code 2."""


# ---------------------------------------------------------------------------------------------
# tolerances


@dataclass(frozen=True)
class Tolerance:
    """A metric may get worse by at most ``abs + rel * |baseline|`` (abs in the metric's unit)."""

    rel: float
    abs: float

    def allowed(self, baseline: float) -> float:
        return self.abs + self.rel * abs(baseline)


class _ToleranceSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    rel: float | None = Field(None, ge=0, description="relative tolerance [-]")
    abs: float | None = Field(None, ge=0, description="absolute tolerance [metric unit]")
    basis: Literal["round-off", "resolution", "quantum"] | None = Field(
        None, description="what abs is sized to: measured round-off, a stated physical resolution, or the "
                          "metric's quantum (one control period, one physics step)")


class _ChaoticSpec(BaseModel):
    """How a chaotic metric is compared across environments: within ``rel`` (from the measured spread
    under a 1e-9 perturbation of the start), or ``outcome``: on pass/fail only."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    rel: float | None = Field(None, gt=0, description="relative band [-] (None: compared on pass/fail only)")
    compare: Literal["band", "outcome"] = Field("band", description="band: within rel; outcome: pass/fail only")


class _CrossVersionSpec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    rel: float = Field(DEFAULT_REL, ge=0, description="relative band of every metric across environments [-]")
    chaotic: dict[str, dict[str, _ChaoticSpec]] = {}


class _TolerancesFile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    default: _ToleranceSpec = _ToleranceSpec()
    metrics: dict[str, _ToleranceSpec] = {}
    scenarios: dict[str, dict[str, _ToleranceSpec]] = {}
    floors: dict[str, float] = {}
    cross_version: _CrossVersionSpec = _CrossVersionSpec()


@dataclass(frozen=True)
class Tolerances:
    """Per-metric tolerances: built-in default <- file ``default`` <- ``metrics.M`` <- ``scenarios.S.M``.

    Each level may set ``rel``, ``abs`` or both; what it leaves out comes from the level before.
    """

    default: Tolerance = Tolerance(DEFAULT_REL, DEFAULT_ABS)
    metrics: dict[str, _ToleranceSpec] = field(default_factory=dict)
    scenarios: dict[str, dict[str, _ToleranceSpec]] = field(default_factory=dict)
    #: per unit, the physical resolution [unit]: across environments no change below it regresses
    floors: dict[str, float] = field(default_factory=dict)
    #: across environments: the relative band of every metric, and the chaotic metrics' bands
    cross_version_rel: float = DEFAULT_REL
    chaotic: dict[str, dict[str, _ChaoticSpec]] = field(default_factory=dict)

    def floor(self, unit: str) -> float:
        """The physical resolution of ``unit`` [unit] (0 where the file states none)."""
        return self.floors.get(unit, 0.0)

    def across(self, scenario: str, metric: str) -> Tolerance | None:
        """The tolerance across environments (another MuJoCo, numpy or platform): the same-environment
        one widened to the cross-version band, its floor raised to the unit's physical resolution and,
        for a chaotic metric, to the band of its measured spread; None where the metric is compared on
        pass/fail only."""
        tol = self.get(scenario, metric)
        chaos = self.chaotic.get(scenario, {}).get(metric)
        if chaos is not None and chaos.compare == "outcome":
            return None
        rel = max(tol.rel, self.cross_version_rel, chaos.rel if chaos is not None and chaos.rel else 0.0)
        unit = METRICS.get(metric).unit if metric in METRICS else ""
        return Tolerance(rel, max(tol.abs, self.floor(unit)))

    def get(self, scenario: str, metric: str) -> Tolerance:
        tol = self.default
        for spec in (self.metrics.get(metric), self.scenarios.get(scenario, {}).get(metric)):
            if spec is not None:
                tol = Tolerance(tol.rel if spec.rel is None else spec.rel, tol.abs if spec.abs is None else spec.abs)
        return tol

    def basis(self, scenario: str, metric: str) -> str:
        """What the metric's absolute floor is sized to (``round-off`` unless the file says otherwise)."""
        basis = "round-off"
        for spec in (self.metrics.get(metric), self.scenarios.get(scenario, {}).get(metric)):
            if spec is not None and spec.basis is not None:
                basis = spec.basis
        return basis

    @classmethod
    def load(cls, path: Path) -> "Tolerances":
        text = _read_text(path, "a YAML tolerance file")
        try:
            raw = load_yaml(text) or {}
        except yaml.YAMLError as exc:
            raise BenchError(f"{path}: invalid YAML: {exc}") from None
        try:
            spec = _TolerancesFile(**raw) if isinstance(raw, dict) else None
        except ValidationError as exc:
            problems = pydantic_problems(exc, "", _TolerancesFile)
            raise BenchError("\n".join(f"{path}: {key}: {msg}" for key, msg in problems)) from None
        if spec is None:
            raise BenchError(f"{path}: expected a mapping with keys default, metrics, scenarios; got {raw!r}")
        names = [*spec.metrics, *(m for per in spec.scenarios.values() for m in per)]
        names += [m for per in spec.cross_version.chaotic.values() for m in per]
        unknown = [m for m in names if m not in METRICS]
        if unknown:
            raise BenchError(f"{path}: unknown metric {unknown[0]!r}; known: {', '.join(METRICS.names())}")
        units = sorted({METRICS.get(m).unit for m in METRICS.names()})
        for unit, value in spec.floors.items():
            if unit not in units:
                raise BenchError(f"{path}: floors: unknown unit {unit!r}; the metrics' units are: {', '.join(units)}")
            if not value >= 0:
                raise BenchError(f"{path}: floors.{unit}: expected a resolution >= 0, got {value!r}")
        for scenario, per in spec.cross_version.chaotic.items():
            for metric, chaos in per.items():
                if (chaos.compare == "band") != (chaos.rel is not None):
                    raise BenchError(f"{path}: cross_version.chaotic.{scenario}.{metric}: expected either "
                                     "{rel: X} (a band) or {compare: outcome} (pass/fail only)")
        base = Tolerance(
            DEFAULT_REL if spec.default.rel is None else spec.default.rel,
            DEFAULT_ABS if spec.default.abs is None else spec.default.abs,
        )
        return cls(base, dict(spec.metrics), {s: dict(m) for s, m in spec.scenarios.items()}, dict(spec.floors),
                   spec.cross_version.rel, {s: dict(m) for s, m in spec.cross_version.chaotic.items()})


def installed_file(name: str) -> Path:
    """A file of the clone's ``benchmarks/`` as installed with this version (package ``wmrsim.benchmarks``)."""
    return Path(str(resources.files("wmrsim.benchmarks").joinpath(name)))


def installed_baseline() -> Path:
    """The baseline installed with this version of wmrsim."""
    return installed_file("baseline.json")


def installed_tolerances() -> Path:
    """The tolerance file installed with this version of wmrsim."""
    return installed_file("tolerances.yaml")


def load_tolerances(path: Path | None = None) -> Tolerances:
    """Tolerances from ``path``; without one, the installed tolerances.yaml."""
    if path is None:
        path = installed_tolerances()
        if not path.is_file():
            raise BenchError(f"{path}: this wmrsim install has no tolerances.yaml (reinstall wmrsim, "
                             "or give --tolerances FILE)")
    return Tolerances.load(path)


# ---------------------------------------------------------------------------------------------
# the suite and running it


def suite(names: Sequence[str] = (), *, overrides: Sequence[str] = ()) -> list[Scenario]:
    """The named scenarios (paths or bundled names), or every bundled scenario tagged ``benchmark``.

    ``overrides`` (``key.path=value``, as ``wmrsim run --set``) apply to every scenario of the suite.
    """
    if names:
        scenarios = [load_scenario(name, overrides=list(overrides)) for name in names]
    else:
        scenarios = [s for s in map(load_scenario, bundled_scenarios()) if "benchmark" in s.tags]
        if overrides:
            scenarios = [load_scenario(s.source, overrides=list(overrides)) for s in scenarios]
    seen: set[str] = set()
    for s in scenarios:
        if s.name in seen:
            raise BenchError(f"two scenarios are named {s.name!r}; baseline entries are keyed by name")
        seen.add(s.name)
    return scenarios


def quick_cases(n_cases: int, k: int = QUICK_CASES) -> list[int]:
    """Indices of ``k`` cases spread evenly over ``n_cases`` (the first and the last for k = 2)."""
    if n_cases <= k:
        return list(range(n_cases))
    return sorted({round(i * (n_cases - 1) / (k - 1)) for i in range(k)})


def _run_one(scenario: Scenario, index: int, keep_trajectory: bool = False, raw: bool = False) -> CaseResult:
    case = run_case(scenario, scenario.starts[index], case=index)
    if not keep_trajectory:
        case.trajectory = None  # workers send back the scores, not the arrays
    if raw and scenario.plant.value == "mujoco":  # bare mj_step on the same model, right after, same process
        case.raw_steps_per_second = raw_steps_per_second(scenario, case=index)
    return case


def run_cases(
    jobs: Sequence[tuple[Scenario, int]], *, workers: int, keep_trajectories: bool = False,
    measure_raw: frozenset[tuple[str, int]] = frozenset(), progress: "Callable[[int, int], None] | None" = None,
    on_case: "Callable[[tuple[str, int], CaseResult], None] | None" = None,
) -> dict[tuple[str, int], CaseResult]:
    """Run (scenario, case index) pairs, on a process pool when ``workers`` > 1; for the pairs in
    ``measure_raw`` also measure bare mj_step on the same model (the throughput check).
    ``progress(done, total)`` and ``on_case((scenario name, index), result)`` are called as each
    case finishes, in the order they finish."""
    report = progress or (lambda done, total: None)
    if workers == 1:
        out = {}
        for n, (s, i) in enumerate(jobs, 1):
            out[(s.name, i)] = _run_one(s, i, keep_trajectories, (s.name, i) in measure_raw)
            report(n, len(jobs))
            if on_case is not None:
                on_case((s.name, i), out[(s.name, i)])
        return out
    from concurrent.futures import as_completed

    from wmrsim.parallel import process_pool, stop

    with process_pool(min(workers, max(len(jobs), 1))) as pool:
        try:
            futures = {(s.name, i): pool.submit(_run_one, s, i, keep_trajectories, (s.name, i) in measure_raw)
                       for s, i in jobs}
            keys = {future: key for key, future in futures.items()}
            for n, future in enumerate(as_completed(futures.values()), 1):
                report(n, len(jobs))
                if on_case is not None:
                    on_case(keys[future], future.result())
            return {key: future.result() for key, future in futures.items()}
        except KeyboardInterrupt:  # Ctrl-C: stop at once, not after the queued cases
            stop(pool)
            raise


class ProgressLines:
    """``progress(done, total)`` for :func:`run_cases` that prints ``bench: 40/98 cases, 12 s`` to
    ``stream`` at most every ``every`` seconds and when the last case is done: plain lines, so a log
    (CI, a pipe) sees the suite move as a terminal does."""

    def __init__(self, stream: Any, *, label: str = "bench", every: float = 5.0) -> None:
        self.stream, self.label, self.every = stream, label, every
        self.began = self.last = time.perf_counter()

    def __call__(self, done: int, total: int) -> None:
        now = time.perf_counter()
        if done == total or now - self.last >= self.every:
            self.last = now
            print(f"{self.label}: {done}/{total} cases, {now - self.began:.0f} s", file=self.stream, flush=True)


class Progress:
    """What a long command (``bench``, ``leaderboard``, ``sweep``) shows on ``stream`` (stderr) as
    its items (scenarios, entries, cases) finish, so that stdout (``--json``) stays the result alone.

    Off a terminal (a pipe, a CI log), or on one without tqdm, one line per item as it finishes:
    ``bench: 3/41 parking: pass, 0 regression(s) (8 case(s), 4.21 s); 12 s``, the count, the item and
    how it did, and the seconds since the start. On a terminal with tqdm installed (``pip install
    'wmrsim[sweep]'``) a bar instead, with the line of each item that failed printed above it.
    ``bar``: True or False forces the choice (default: whether ``stream`` is a terminal).
    :meth:`start` gives the number of items, when the caller learns it.
    """

    #: the one started last: what a Ctrl-C's summary counts (:meth:`interrupted`)
    current: "Progress | None" = None

    def __init__(self, label: str, *, stream: Any = None, unit: str = "scenario", bar: bool | None = None) -> None:
        import sys

        self.stream = sys.stderr if stream is None else stream
        self.label, self.unit, self.total, self.done = label, unit, 0, 0
        self.failed = 0
        self.began = time.perf_counter()
        if bar is None:
            isatty = getattr(self.stream, "isatty", None)
            bar = bool(isatty and isatty())
        self.want_bar, self.bar = bar, None

    def start(self, total: int, *, done: int = 0) -> "Progress":
        """Count ``total`` items, ``done`` of them already (a resumed sweep); the bar (if any) opens now."""
        self.total, self.done = total, done
        self.began = time.perf_counter()
        Progress.current = self
        if self.want_bar and self.bar is None:
            try:
                from tqdm import tqdm
            except ImportError:  # lines, then
                self.want_bar = False
            else:
                self.bar = tqdm(total=total, initial=done, unit=self.unit, desc=self.label, file=self.stream,
                                dynamic_ncols=True, leave=True)
        return self

    def item(self, text: str, *, failed: bool = False) -> None:
        """One item finished: ``text`` says which and how it did; ``failed`` ones stay above a bar."""
        self.done += 1
        self.failed += failed
        line = f"{self.label}: {self.done}/{self.total} {text}; {time.perf_counter() - self.began:.0f} s"
        if self.bar is not None:
            if failed:
                self.bar.write(line, file=self.stream)
            self.bar.update(1)
        else:
            print(line, file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def interrupted(self) -> str | None:
        """The partial summary after Ctrl-C (how many items finished, how many of them failed), or
        None when every item had finished."""
        self.close()
        if self.done >= self.total:
            return None
        return (f"{self.label}: interrupted after {self.done} of {self.total} {self.unit}(s) finished "
                f"({self.failed} failed); the rest did not run")


def _scenario_lines(progress: Progress, scenarios: Sequence[Scenario], picks: dict[str, list[int]],
                    line: Callable[[Scenario, list[CaseResult]], tuple[str, bool]],
                    ) -> Callable[[tuple[str, int], CaseResult], None]:
    """``on_case`` for :func:`run_cases` that gives ``progress`` one item per scenario, when the last
    of its ``picks`` comes back: ``name: <line's text> (N case(s), T s)``, T the wall time of its
    cases (with their kinematic twins); ``line(scenario, cases)`` -> (text, failed). Starts ``progress``."""
    by_name = {s.name: s for s in scenarios}
    arrived: dict[str, dict[int, CaseResult]] = {s.name: {} for s in scenarios}

    def on_case(key: tuple[str, int], case: CaseResult) -> None:
        name, index = key
        arrived[name][index] = case
        if len(arrived[name]) == len(picks[name]):
            cases = [arrived[name][i] for i in picks[name]]
            text, failed = line(by_name[name], cases)
            seconds = sum(c.wall_time_s + c.twin_wall_time_s for c in cases)
            progress.item(f"{name}: {text} ({len(cases)} case(s), {seconds:.2f} s)", failed=failed)

    progress.start(sum(1 for s in scenarios if picks[s.name]))
    return on_case


def throughput(reports: list["ScenarioReport"]) -> list[Throughput]:
    """Per scenario, its first case's closed loop [physics steps/s] against raw mj_step on its model."""
    rows = []
    for s in reports:
        case = s.results[0] if s.results else None
        if case is not None and case.raw_steps_per_second and case.loop_wall_time_s > 0 and case.status == "ok":
            rows.append(Throughput(s.name, case.sim_steps / case.loop_wall_time_s, case.raw_steps_per_second))
    return rows


#: the environment keys whose difference moves the numbers themselves (floating-point operations in
#: another order, another contact solver): across them metrics are compared with the cross-version band
NUMERICS_KEYS = ("mujoco", "numpy", "platform")


def environment() -> dict[str, str]:
    """What a baseline's numbers depend on: wmrsim, mujoco, numpy and Python versions, OS and CPU type."""
    import mujoco
    import numpy

    from wmrsim import __version__

    return {
        "wmrsim": __version__,
        "mujoco": mujoco.__version__,
        "numpy": numpy.__version__,
        "python": platform.python_version(),
        "platform": f"{platform.system()}-{platform.machine()}",
    }


def numerics_change(baseline_env: dict[str, str], env: dict[str, str]) -> str:
    """``"mujoco 4.0.1 -> 4.1.0"`` (each of :data:`NUMERICS_KEYS` that differs), or "" when none does.

    A baseline that does not record a key (older baselines have no numpy) is taken to agree on it."""
    return ", ".join(f"{k} {baseline_env[k]} -> {env.get(k, '?')}" for k in NUMERICS_KEYS
                     if k in baseline_env and baseline_env[k] != env.get(k))


# ---------------------------------------------------------------------------------------------
# comparing with the baseline


@dataclass(frozen=True)
class Finding:
    """One difference from the baseline. ``kind``: regression, improvement, or changed (a move beyond
    the same-environment tolerance but inside the cross-version band: the simulator changed, not the
    code; never a failure)."""

    kind: str
    scenario: str
    case: int | None
    metric: str
    baseline: Any
    now: Any
    detail: str = ""

    def describe(self) -> str:
        where = f"{self.scenario} case {self.case}" if self.case is not None else self.scenario
        if self.metric == "baseline":  # no entry to compare with
            return f"{self.kind.upper()}: {where}: {self.detail}"
        text = f"{self.kind.upper()}: {where}: {self.metric}: baseline {_fmt(self.baseline)}, now {_fmt(self.now)}"
        return f"{text} ({self.detail})" if self.detail else text


def _fmt(value: Any) -> str:
    if value is None:
        return "never"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _number(value: Any) -> float | None:
    """None for None/NaN (no value: the worst), else the float."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    return float(value)


def metric_direction(metric: str) -> str:
    """``"lower"``, ``"higher"`` or ``"none"`` (no better side: compared on both sides).

    An unknown metric (in an old baseline) is compared on both sides.
    """
    return METRICS.get(metric).direction if metric in METRICS else "none"


def compare_metric(scenario: str, case: int, metric: str, baseline: Any, now: Any, tol: Tolerance) -> Finding | None:
    """A regression or improvement of one metric beyond its tolerance, or None.

    A metric without a better direction regresses when it moves either way beyond its tolerance.
    """
    b, n = _number(baseline), _number(now)
    if b is None and n is None:
        return None
    direction = metric_direction(metric)
    if b is None:
        kind = "regression" if direction == "none" else "improvement"
        return Finding(kind, scenario, case, metric, baseline, now, "now has a value")
    if n is None:
        return Finding("regression", scenario, case, metric, baseline, now, "no value now (never reached)")
    allowed = tol.allowed(b)
    if abs(n - b) <= allowed:
        return None
    bound = f"allowed change {allowed:.3g} (rel {tol.rel:g}, abs {tol.abs:g})"
    if direction == "none":
        return Finding("regression", scenario, case, metric, baseline, now,
                       f"no better direction, compared on both sides; {bound}")
    worse_by = (n - b) if direction == "lower" else (b - n)
    return Finding("regression" if worse_by > 0 else "improvement", scenario, case, metric, baseline, now,
                   f"{direction} is better; {bound}")


def compare_across(scenario: str, case: int, metric: str, baseline: Any, now: Any,
                   tolerances: Tolerances) -> Finding | None:
    """:func:`compare_metric` for a baseline made on another environment.

    A move beyond the same-environment tolerance, either way, is then compared with the cross-version
    band (:meth:`Tolerances.across`); inside it, it becomes a ``changed`` finding. A chaotic metric
    compared on pass/fail only is always ``changed`` when it moves (its case's pass/fail is compared
    apart, in :func:`compare_case`).
    """
    finding = compare_metric(scenario, case, metric, baseline, now, tolerances.get(scenario, metric))
    if finding is None:
        return None
    wide = tolerances.across(scenario, metric)
    if wide is None:
        return dataclasses.replace(finding, kind="changed", detail="chaotic: compared on pass/fail only")
    beyond = compare_metric(scenario, case, metric, baseline, now, wide)
    if beyond is not None:
        return dataclasses.replace(beyond, detail=f"beyond the cross-version band; {beyond.detail}")
    chaos = tolerances.chaotic.get(scenario, {}).get(metric)
    what = "chaotic, within the band of its measured spread" if chaos is not None else "within the cross-version band"
    return dataclasses.replace(finding, kind="changed",
                               detail=f"{what} (rel {wide.rel:g}, abs {wide.abs:g})")


def compare_case(scenario: str, index: int, baseline: dict[str, Any], now: dict[str, Any], tolerances: Tolerances,
                 *, across: bool = False) -> list[Finding]:
    """Status, pass/fail and every baseline metric of one case; ``across``: the baseline was made on
    another environment (:func:`compare_across`)."""
    findings: list[Finding] = []
    if [round(v, 9) for v in baseline["start"]] != [round(v, 9) for v in now["start"]]:
        return [Finding("regression", scenario, index, "start", baseline["start"], now["start"],
                        "the scenario's start poses changed; version the scenario or run --update-baseline")]
    if baseline["status"] == "ok" and now["status"] != "ok":
        findings.append(Finding("regression", scenario, index, "status", "ok", now["status"], now.get("reason") or ""))
    if baseline["passed"] and not now["passed"]:
        findings.append(Finding("regression", scenario, index, "passed", True, False,
                                "fails its score on " + (", ".join(now["failed"]) or now["status"])))
    elif now["passed"] and not baseline["passed"]:
        findings.append(Finding("improvement", scenario, index, "passed", False, True, "passes its score now"))
    for metric, value in baseline["metrics"].items():
        if metric not in now["metrics"]:
            findings.append(Finding("regression", scenario, index, metric, value, None, "metric no longer reported"))
            continue
        if across:
            finding = compare_across(scenario, index, metric, value, now["metrics"][metric], tolerances)
        else:
            finding = compare_metric(scenario, index, metric, value, now["metrics"][metric],
                                     tolerances.get(scenario, metric))
        if finding is not None:
            findings.append(finding)
    return findings


@dataclass
class ScenarioReport:
    name: str
    cases: list[int]
    n_cases: int
    passed: bool
    findings: list[Finding]
    scenario: Scenario | None = field(default=None, repr=False)
    results: list[CaseResult] = field(default_factory=list, repr=False)

    @property
    def regressions(self) -> list[Finding]:
        return [f for f in self.findings if f.kind == "regression"]

    @property
    def improvements(self) -> list[Finding]:
        return [f for f in self.findings if f.kind == "improvement"]

    @property
    def changes(self) -> list[Finding]:
        return [f for f in self.findings if f.kind == "changed"]

    @property
    def controller_time(self) -> dict[str, Any] | None:
        """The controller's compute time over the cases run (``wmrsim.compute_time.combine``): recorded
        in the report, never compared with the baseline and never a regression."""
        return compute_time.combine(c.controller_time for c in self.results)


@dataclass
class BenchReport:
    """Everything ``wmrsim bench`` found; ``ok`` is False when anything regressed."""

    scenarios: list[ScenarioReport]
    environment: dict[str, str]
    baseline_environment: dict[str, str]
    quick: bool
    wall_time_s: float
    sim_steps: int
    overrides: tuple[str, ...] = ()
    #: per scenario, the closed loop against raw mj_step (the first case run); never fails the bench
    throughput: list[Throughput] = field(default_factory=list)
    #: how the metrics were compared: "same environment", "cross-version" or "strict"
    comparison: str = "same environment"

    @property
    def numerics_change(self) -> str:
        """``"mujoco 4.0.1 -> 4.1.0"``: what moved the numbers, or "" (see :func:`numerics_change`)."""
        return numerics_change(self.baseline_environment, self.environment)

    @property
    def ok(self) -> bool:
        return not any(s.regressions for s in self.scenarios)

    @property
    def environment_differences(self) -> list[str]:
        keys = sorted(set(self.environment) | set(self.baseline_environment))
        return [f"{k}: baseline {self.baseline_environment.get(k, '?')}, here {self.environment.get(k, '?')}"
                for k in keys if self.environment.get(k) != self.baseline_environment.get(k)]

    def to_dict(self) -> dict[str, Any]:
        return {
            "passed": self.ok,
            "quick": self.quick,
            "overrides": list(self.overrides),
            "wall_time_s": self.wall_time_s,
            "sim_steps": self.sim_steps,
            "environment": self.environment,
            "baseline_environment": self.baseline_environment,
            "environment_differences": self.environment_differences,
            "comparison": self.comparison,
            "numerics_change": self.numerics_change,
            "throughput": [{"scenario": t.scenario, "loop_steps_per_s": t.loop, "raw_steps_per_s": t.raw,
                            "ratio": t.ratio} for t in self.throughput],
            "throughput_warning": throughput_warning(self.throughput),
            "scenarios": [
                {"name": s.name, "cases": s.cases, "n_cases": s.n_cases, "score_passed": s.passed,
                 "controller_time": s.controller_time,
                 "regressions": [asdict(f) for f in s.regressions],
                 "improvements": [asdict(f) for f in s.improvements],
                 "changes": [asdict(f) for f in s.changes]}
                for s in self.scenarios
            ],
        }


# ---------------------------------------------------------------------------------------------
# the two entry points


def _read_text(path: Path, expected: str) -> str:
    """The UTF-8 text of ``path``; BenchError (exit 2) saying what was ``expected`` when it is not one."""
    if path.is_dir():
        raise BenchError(f"{path}: is a folder; expected {expected}")
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise BenchError(f"{path}: not a UTF-8 text file (byte {exc.start}: {exc.reason}); expected {expected}") from None
    except OSError as exc:
        raise BenchError(f"{path}: cannot read it ({exc.strerror or exc}); expected {expected}") from None


def read_baseline(path: Path) -> dict[str, Any]:
    """The baseline at ``path``; BenchError (exit 2) naming the file and the fix when it is not one."""
    if not path.exists():
        raise BenchError(f"{path}: no baseline there; leave out --baseline to compare with the baseline installed "
                         f"with wmrsim, or make this one with `wmrsim bench --baseline {path} --update-baseline`")
    text = _read_text(path, "a wmrsim baseline JSON file")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise BenchError(f"{path}: not valid JSON ({exc}); expected a wmrsim baseline JSON file") from None
    if not isinstance(data, dict) or data.get("format") != BASELINE_FORMAT or not isinstance(data.get("scenarios"), dict):
        raise BenchError(f"{path}: not a wmrsim baseline (expected a JSON object with format {BASELINE_FORMAT} and "
                         f"scenarios); make one with `wmrsim bench --baseline {path} --update-baseline`")
    return data


def default_baseline() -> Path:
    """The installed baseline, or BenchError saying what to do when this install has none."""
    path = installed_baseline()
    if not path.is_file():
        raise BenchError(f"{path}: this wmrsim install has no baseline.json (reinstall wmrsim, or compare with "
                         "a baseline file of your own: --baseline FILE)")
    return path


def bench(
    names: Sequence[str] = (),
    *,
    baseline_path: Path | None = None,
    tolerances: Tolerances | None = None,
    overrides: Sequence[str] = (),
    quick: bool = False,
    workers: int = 1,
    keep_trajectories: bool = False,
    strict: bool = False,
    progress: "Progress | Callable[[int, int], None] | None" = None,
) -> BenchReport:
    """Run the suite (all cases, or the quick ones) and compare it with the baseline.

    ``baseline_path`` defaults to the installed baseline; ``tolerances`` to the installed
    tolerances.yaml. ``overrides`` (``key.path=value``) change every scenario of the suite, e.g. to
    see what a change of gains does to the scores. ``keep_trajectories`` keeps each case's recorded
    arrays (for plots and the HTML report). A baseline made with another MuJoCo, numpy or platform
    (:data:`NUMERICS_KEYS`) is compared with the cross-version band, and what moved inside it is
    reported as ``changed``; ``strict`` compares with the same-environment tolerances all the same.
    ``progress``: a :class:`Progress` (one line per scenario as its last case finishes: its score,
    its regressions and its cases' wall time), or ``progress(done, total)``, called as each case
    finishes (:class:`ProgressLines`).
    """
    baseline = read_baseline(baseline_path or default_baseline())
    tolerances = tolerances or load_tolerances()
    here = environment()
    across = bool(numerics_change(baseline.get("environment", {}), here)) and not strict
    scenarios = suite(names, overrides=overrides)
    picks = {s.name: quick_cases(len(s.starts)) if quick else list(range(len(s.starts))) for s in scenarios}

    def report_of(s: Scenario, cases: list[CaseResult]) -> ScenarioReport:
        entry = baseline["scenarios"].get(s.name)
        findings: list[Finding] = []
        if entry is None:
            findings.append(Finding("regression", s.name, None, "baseline", None, None,
                                    "scenario is not in the baseline; add it with --update-baseline"))
        elif len(entry["cases"]) != len(s.starts):
            findings.append(Finding("regression", s.name, None, "cases", len(entry["cases"]), len(s.starts),
                                    "the number of cases changed; version the scenario or run --update-baseline"))
        else:
            findings.extend(numerics_findings(s, entry, overridden=bool(overrides)))
            for i, case in zip(picks[s.name], cases):
                findings.extend(compare_case(s.name, i, entry["cases"][i], case.to_dict(), tolerances, across=across))
        return ScenarioReport(s.name, picks[s.name], len(s.starts), _score_passed(s, cases, quick), findings,
                              scenario=s, results=cases)

    finished: dict[str, ScenarioReport] = {}  # made as each scenario's last case comes back (for its line)

    def line(s: Scenario, cases: list[CaseResult]) -> tuple[str, bool]:
        finished[s.name] = r = report_of(s, cases)
        return (f"{'pass' if r.passed else 'FAIL'}, {len(r.regressions)} regression(s)",
                not r.passed or bool(r.regressions))

    on_case = _scenario_lines(progress, scenarios, picks, line) if isinstance(progress, Progress) else None
    began = time.perf_counter()
    try:
        done = run_cases([(s, i) for s in scenarios for i in picks[s.name]], workers=workers,
                         keep_trajectories=keep_trajectories,
                         progress=None if isinstance(progress, Progress) else progress,
                         measure_raw=frozenset((s.name, picks[s.name][0]) for s in scenarios if picks[s.name]),
                         on_case=on_case)
    finally:
        if isinstance(progress, Progress):
            progress.close()
    wall = time.perf_counter() - began

    reports = [finished.get(s.name) or report_of(s, [done[(s.name, i)] for i in picks[s.name]]) for s in scenarios]
    return BenchReport(
        reports, here, baseline.get("environment", {}), quick, wall,
        sum(c.sim_steps for c in done.values()), tuple(overrides), throughput=throughput(reports),
        comparison="cross-version" if across else ("strict" if strict else "same environment"),
    )


def tyre_record(scenario: Scenario) -> dict[str, Any] | None:
    """The scenario's resolved tyre model as the baseline records it (None: not resolved)."""
    return None if scenario.tyres is None else scenario.tyres.as_dict()


def drive_record(scenario: Scenario) -> dict[str, Any] | None:
    """The scenario's resolved drive train as the baseline records it (None: not resolved)."""
    return None if scenario.drive is None else scenario.drive.as_dict()


def numerics_findings(scenario: Scenario, entry: dict[str, Any], *, overridden: bool = False,
                      record: Path | None = None) -> list[Finding]:
    """The scenario's clocks and tyre model against the baseline's (a regression, or ``changed`` under
    ``--set``), and
    its ``wmrsim converge`` study (benchmarks/convergence.json): a study of another version of a bundled
    scenario no longer says how much of its scores is numerics (a regression)."""
    from wmrsim import convergence

    out = []
    recorded = entry.get("rates")
    if recorded is not None and recorded != scenario.rates:
        out.append(Finding("changed" if overridden else "regression", scenario.name, None, "rates", recorded,
                           scenario.rates, "the physics step, the inner loop's rate, the control period or the "
                           "integrator changed" + ("" if overridden else "; run --update-baseline")))
    tyres = entry.get("tyres")
    if tyres is not None and tyres != tyre_record(scenario):
        out.append(Finding("changed" if overridden else "regression", scenario.name, None, "tyres", tyres,
                           tyre_record(scenario), "the tyre model or its parameters changed (docs/tyres.md)"
                           + ("" if overridden else "; run --update-baseline")))
    drive = entry.get("drive")
    if drive is not None and drive != drive_record(scenario):
        out.append(Finding("changed" if overridden else "regression", scenario.name, None, "drive", drive,
                           drive_record(scenario), "the drive train or its datasheet changed (docs/drivetrain.md)"
                           + ("" if overridden else "; run --update-baseline")))
    study = convergence.recorded_study(scenario.name, record)
    bundled = not scenario.source.startswith("<") and Path(scenario.source).resolve().parent == scenario_dir().resolve()
    if bundled and not overridden and study is not None and study.get("fingerprint") != convergence.fingerprint(scenario):
        out.append(Finding("regression", scenario.name, None, "convergence", study.get("fingerprint"),
                           convergence.fingerprint(scenario), "the scenario changed since its convergence study; "
                           f"run {convergence.UPDATE_COMMAND}"))
    return out


def _score_passed(scenario: Scenario, cases: list[CaseResult], quick: bool) -> bool:
    """Whether the cases run pass the scenario's score: each case's bounds, and, where every case ran, the
    bounds on aggregates over the cases (``reachable_save_rate``; the quick suite runs too few cases to
    judge them, so there only the cases count)."""
    if quick and len(cases) < len(scenario.starts):
        return all(c.passed for c in cases)
    return aggregate(scenario, cases, wall_time_s=0.0).passed


def update_baseline(names: Sequence[str] = (), *, baseline_path: Path, workers: int = 1,
                    progress: "Progress | Callable[[int, int], None] | None" = None) -> dict[str, Any]:
    """Run every case of the suite and write the baseline at ``baseline_path`` (atomically);
    ``progress`` as :func:`bench` takes it.

    Named scenarios replace only their entries. The path is always explicit: the installed baseline
    is never rewritten behind the caller's back (the clone's is ``benchmarks/baseline.json``).
    """
    check_output_file(baseline_path, "--baseline")
    scenarios = suite(names)
    picks = {s.name: list(range(len(s.starts))) for s in scenarios}
    try:
        done = run_cases([(s, i) for s in scenarios for i in picks[s.name]], workers=workers,
                         progress=None if isinstance(progress, Progress) else progress,
                         on_case=_scenario_lines(progress, scenarios, picks, lambda s, cases: ("recorded", False))
                         if isinstance(progress, Progress) else None)
    finally:
        if isinstance(progress, Progress):
            progress.close()
    entries: dict[str, Any] = {}
    if names and baseline_path.exists():
        entries = dict(read_baseline(baseline_path)["scenarios"])
    for s in scenarios:
        entries[s.name] = {
            "source": Path(s.source).name,
            "rates": s.rates,
            "tyres": tyre_record(s),
            "drive": drive_record(s),
            "cases": [done[(s.name, i)].to_dict() for i in range(len(s.starts))],
        }
    data = {"format": BASELINE_FORMAT, "environment": environment(),
            "scenarios": {name: entries[name] for name in sorted(entries)}}
    atomic_write_text(baseline_path, json.dumps(data, indent=1, allow_nan=False) + "\n")
    return data


def check_output_file(path: Path, option: str) -> None:
    """BenchError (exit 2) before any run when ``path`` cannot be written as a file."""
    if path.is_dir():
        raise BenchError(f"{option} {path}: is a folder; expected a file name")
    if not path.parent.is_dir():
        raise BenchError(f"{option} {path}: folder {path.parent} does not exist; create it first "
                         f"(mkdir -p {path.parent})")


def check_output_dir(path: Path, option: str) -> None:
    """BenchError (exit 2) before any run when ``path`` is a file, not a folder."""
    if path.exists() and not path.is_dir():
        raise BenchError(f"{option} {path}: is a file; expected a folder (it is created if missing)")


# ---------------------------------------------------------------------------------------------
# output


def _compute_cells(figures: dict[str, Any] | None) -> list[str]:
    """``mean/max`` [ms] and the deadline misses of a scenario's compute time (``-`` where not measured)."""
    if figures is None:
        return ["-", "-"]
    return [f"{compute_time.milliseconds(figures['controller_time_mean'])}/"
            f"{compute_time.milliseconds(figures['controller_time_max'])}", str(figures["deadline_misses"])]


#: the bench table's columns, in the order they are kept when they do not all fit (``--wide``: all)
REPORT_PRIORITY = ("scenario", "score", "regressions", "improvements", "cases", "ctrl ms mean/max", "misses")


def format_report(report: BenchReport, *, width: int | None = tables.WIDTH) -> str:
    """A readable table (one row per scenario) followed by each regression and improvement.

    ``ctrl ms mean/max`` and ``misses`` are the controller's compute time (wall-clock, this machine):
    recorded, never compared with the baseline. ``width`` [characters] (the CLI's default 120; None:
    no limit, ``--wide``): the table keeps the columns of :data:`REPORT_PRIORITY` that fit, and names
    the others on a line of its own; the summary lines are wrapped to it. Each finding stays on one
    line, however long, so that a search finds it whole."""
    header = ["scenario", "cases", "score", "regressions", "improvements", "ctrl ms mean/max", "misses"]
    rows = [[s.name, f"{len(s.cases)}/{s.n_cases}", "pass" if s.passed else "FAIL",
             str(len(s.regressions)), str(len(s.improvements)), *_compute_cells(s.controller_time)]
            for s in report.scenarios]
    columns = [tables.Column(h, [r[j] for r in rows], priority=REPORT_PRIORITY.index(h),
                             essential=REPORT_PRIORITY.index(h) < REPORT_PRIORITY.index("cases"))
               for j, h in enumerate(header)]
    out, hidden = tables.render(columns, width=width)
    more = tables.more_note(hidden, width=width)
    out += [more] if more else []
    out.append("")
    out += [f.describe() for s in report.scenarios for f in s.regressions]
    out += [f.describe() for s in report.scenarios for f in s.improvements]
    changes = [f for s in report.scenarios for f in s.changes]
    if changes:
        out += ["", f"changed with {report.numerics_change} ({len(changes)} values moved within the cross-version "
                    "band; not regressions):"]
        out += [f"  {f.describe()}" for f in changes]
        out.append("")
    verdict = "PASSED: no regressions" if report.ok else "FAILED: regressions against the baseline"
    mode = "quick suite" if report.quick else "full suite"
    if report.comparison == "cross-version":
        mode += f", cross-version comparison: {report.numerics_change}"
    elif report.comparison == "strict" and report.numerics_change:
        mode += f", strict comparison across {report.numerics_change}"
    if report.overrides:
        mode += ", with --set " + " ".join(report.overrides)
    out.append(tables.wrap(f"{verdict} ({mode}, {report.sim_steps} physics steps in {report.wall_time_s:.1f} s)",
                           width=width))
    out += [tables.wrap(line, width=width) for line in _throughput_lines(report)]
    return "\n".join(out)


def _throughput_lines(report: BenchReport, *, warn: bool = False) -> list[str]:
    """The throughput summary line (and with ``warn`` the warning, where the loop ran below 0.5x
    raw mj_step; the CLI prints that one to stderr)."""
    if not report.throughput:
        return []
    ratios = sorted(t.ratio for t in report.throughput)
    lines = [f"throughput: closed loop / raw mj_step on the same model: median {statistics.median(ratios):.2f}x, "
             f"lowest {ratios[0]:.2f}x ({len(ratios)} scenarios, first case each)"]
    warned = throughput_warning(report.throughput) if warn else None
    return lines + ([warned] if warned else [])


def format_markdown(report: BenchReport) -> str:
    """A Markdown summary for CI logs (e.g. ``$GITHUB_STEP_SUMMARY``)."""
    mode = "quick suite" if report.quick else "full suite"
    if report.overrides:
        mode += ", with --set " + " ".join(f"`{o}`" for o in report.overrides)
    out = [f"## wmrsim bench: {'passed' if report.ok else 'REGRESSED'} ({mode})", ""]
    if report.environment_differences:
        out += ["> **Warning:** the baseline was made on a different environment:", ">"]
        out += [f"> - {d}" for d in report.environment_differences]
        if report.comparison == "cross-version":
            out += [">", f"> Compared with the cross-version band ({report.numerics_change}); `--strict` compares "
                         "exactly."]
        out += [""]
    out += ["| scenario | cases | score | regressions | improvements | ctrl ms mean/max | misses |",
            "|---|---|---|---|---|---|---|"]
    out += [f"| {s.name} | {len(s.cases)}/{s.n_cases} | {'pass' if s.passed else 'FAIL'} | "
            f"{len(s.regressions)} | {len(s.improvements)} | {' | '.join(_compute_cells(s.controller_time))} |"
            for s in report.scenarios]
    table = ["| kind | scenario | case | metric | baseline | now | note |", "|---|---|---|---|---|---|---|"]
    row = lambda f: (f"| {f.kind} | {f.scenario} | {'' if f.case is None else f.case} | {f.metric} | "  # noqa: E731
                     f"{_fmt(f.baseline)} | {_fmt(f.now)} | {f.detail} |")
    findings = [f for s in report.scenarios for f in (*s.regressions, *s.improvements)]
    if findings:
        out += ["", *table, *map(row, findings)]
    changes = [f for s in report.scenarios for f in s.changes]
    if changes:
        out += ["", f"### Changed with {report.numerics_change} (within the cross-version band; not regressions)",
                "", *table, *map(row, changes)]
    out += ["", f"{report.sim_steps} physics steps in {report.wall_time_s:.1f} s. `ctrl ms`: the controller's "
            "`command()` wall time on this machine (mean/max); `misses`: calls longer than the control period; "
            "recorded, never compared with the baseline."]
    throughput_note = _throughput_lines(report, warn=True)
    if throughput_note:
        out += ["", *(f"> {line}" for line in throughput_note)]
    return "\n".join(out) + "\n"


__all__ = [
    "BenchError", "BenchReport", "Finding", "Tolerance", "Tolerances", "bench", "update_baseline", "load_tolerances",
    "quick_cases", "suite", "environment", "format_report", "format_markdown", "installed_baseline",
    "installed_tolerances", "metric_direction", "compare_metric", "compare_across", "read_baseline",
    "numerics_change", "NUMERICS_KEYS",
]


def write_html(report: BenchReport, directory: Path) -> Path:
    """``directory/report.html``: per scenario its metrics table, pass/fail, findings and plots.

    Needs the report's trajectories (``bench(..., keep_trajectories=True)``) and the ``plots`` extra.
    """
    from wmrsim.plots import write_plots
    from wmrsim.report import ReportEntry, write_report
    from wmrsim.runner import aggregate

    entries = []
    for s in report.scenarios:
        result = aggregate(s.scenario, s.results, wall_time_s=0.0).to_dict()
        plot_dir = directory / s.name
        plots = write_plots(s.scenario, [c.trajectory for c in s.results], plot_dir, cases=result["cases"])
        notes = "; ".join(f.describe() for f in s.findings) or "no change against the baseline"
        score = {name: {k: v for k, v in (("max", b.max), ("min", b.min)) if v is not None}
                 for name, b in s.scenario.score.items()}
        entries.append(ReportEntry(result=result, score=score, plots=plots, scenario=s.scenario,
                                   description=f"{s.scenario.description.strip()} Benchmark: {notes}."))
    title = "wmrsim bench" + (" (quick suite)" if report.quick else "")
    return write_report(entries, directory, title=title)

