"""Parameter sweeps: grids, lists of starts and seeded random draws over a base scenario.

A sweep names a base scenario and its axes. ``controller.k_rho: [1, 2, 3]`` is a grid;
``start: [[1, 0, 0], [0, 1, 1.57]]`` a list of start poses (default: the base scenario's starts);
``{uniform: [a, b]}`` and ``{normal: [mu, sigma]}`` draw any numeric field from one
``numpy.random.Generator(seed)``. Cases are the product grid x samples x starts, in that order
(starts vary fastest). The ``samples`` random draws are made once and shared by every grid point
(common random numbers), so two gains are compared on the same perturbations.

Each finished case is one JSON line in the results file, written by this process as the case
finishes (``pandas.read_json(path, lines=True)`` reads it): ``case``, ``sweep`` (the sweep's
fingerprint), one column per axis, ``status`` (ok, diverged, error, crashed), ``passed``,
``failed`` (the score metrics it failed), ``error``, ``time`` (of divergence) and the metrics.
Rows hold only deterministic values, so the local pool and Ray give identical rows.
``resume`` skips the cases already in the file.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from wmrsim.kinematics import Pose
from wmrsim.metrics import METRICS
from wmrsim.recorded import json_safe
from wmrsim.scenario import Scenario, ScenarioError, apply_overrides, dump_yaml, read_yaml, resolve_path, validate
from wmrsim.scenario import pydantic_problems  # the same error wording as scenario files
from wmrsim.tasks import TASKS, parse_pose

#: row columns that are neither axes nor metrics
ROW_KEYS = ("case", "sweep", "status", "passed", "failed", "error", "time")
STATUSES = ("ok", "diverged", "error", "crashed")


class SweepError(ValueError):
    """Bad sweep input (file, axis, results file): exit code 2."""


# ---------------------------------------------------------------------------------------------
# the sweep specification


@dataclass(frozen=True)
class Uniform:
    """Uniform draw on [low, high]."""

    low: float
    high: float

    def draw(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.low, self.high))

    def to_dict(self) -> dict[str, list[float]]:
        return {"uniform": [self.low, self.high]}


@dataclass(frozen=True)
class Normal:
    """Normal draw with mean ``mu`` and standard deviation ``sigma`` (same unit as the field)."""

    mu: float
    sigma: float

    def draw(self, rng: np.random.Generator) -> float:
        return float(rng.normal(self.mu, self.sigma))

    def to_dict(self) -> dict[str, list[float]]:
        return {"normal": [self.mu, self.sigma]}


@dataclass(frozen=True)
class Axis:
    """One swept field (a scenario key path): a grid of ``values`` or a random ``draw``."""

    path: str
    values: tuple[Any, ...] | None = None
    draw: Uniform | Normal | None = None

    def to_dict(self) -> Any:
        return list(self.values) if self.values is not None else self.draw.to_dict()


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def parse_axis(path: str, value: Any, source: str) -> Axis:
    """An axis from its YAML value: a non-empty list (grid), ``{uniform: [a, b]}`` or ``{normal: [mu, sigma]}``."""
    where = f"{source}: axes.{path}"
    if isinstance(value, dict) and len(value) == 1:
        (kind, args), = value.items()
        if kind in ("uniform", "normal"):
            if not (isinstance(args, list) and len(args) == 2 and all(map(_number, args))):
                raise SweepError(f"{where}: {kind} takes two numbers [{'a, b' if kind == 'uniform' else 'mu, sigma'}], got {args!r}")
            a, b = float(args[0]), float(args[1])
            if kind == "uniform":
                if a > b:
                    raise SweepError(f"{where}: uniform [a, b] needs a <= b, got {args!r}")
                return Axis(path, draw=Uniform(a, b))
            if b < 0:
                raise SweepError(f"{where}: normal [mu, sigma] needs sigma >= 0, got {args!r}")
            return Axis(path, draw=Normal(a, b))
    if isinstance(value, list) and value:
        if path == "start":
            try:
                return Axis(path, values=tuple(tuple(parse_pose(v)) for v in value))
            except ValueError as exc:
                raise SweepError(f"{where}: {exc}") from None
        return Axis(path, values=tuple(value))
    raise SweepError(
        f"{where}: expected a non-empty list of values (a grid), {{uniform: [a, b]}} or {{normal: [mu, sigma]}}, "
        f"got {value!r}"
    )


class _SweepFile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    scenario: str = Field(description="base scenario: a path (relative to the sweep file) or a bundled name")
    set: dict[str, Any] = Field({}, description="fixed overrides, key.path: value")
    axes: dict[str, Any] = Field({}, description="key.path: grid list | {uniform: [a, b]} | {normal: [mu, sigma]}")
    samples: int = Field(1, ge=1, description="random draws per grid point")
    seed: int = Field(0, description="seed of the numpy Generator that makes the draws")
    force: bool = Field(False, description="run gains that break the controller's conditions")


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: the base scenario (after fixed overrides) and its axes."""

    base_raw: dict[str, Any]
    origin: str
    axes: tuple[Axis, ...]
    samples: int = 1
    seed: int = 0
    force: bool = False

    @property
    def fingerprint(self) -> str:
        """A hash of everything that decides the cases: a results file belongs to one sweep."""
        text = json.dumps({"base": self.base_raw, "axes": {a.path: a.to_dict() for a in self.axes},
                           "samples": self.samples, "seed": self.seed, "force": self.force},
                          sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:12]


def make_sweep(
    scenario: str,
    *,
    axes: dict[str, Any],
    overrides: Sequence[str] = (),
    samples: int = 1,
    seed: int = 0,
    force: bool = False,
    source: str = "<sweep>",
    base_dir: Path | None = None,
) -> Sweep:
    """A sweep from its parts (what a sweep file or the CLI flags say)."""
    path = Path(scenario)
    if base_dir is not None and not path.is_absolute() and (base_dir / path).exists():
        path = base_dir / path
    resolved = resolve_path(path if path.exists() else scenario)
    raw = apply_overrides(read_yaml(resolved), list(overrides), str(resolved))
    validate(copy.deepcopy(raw), str(resolved), force=force)  # the base itself must be valid
    parsed = tuple(parse_axis(name, value, source) for name, value in axes.items())
    if samples > 1 and not any(a.draw for a in parsed):
        raise SweepError(f"{source}: samples: got {samples}, but no axis is random ({{uniform: ..}} or {{normal: ..}})")
    return Sweep(raw, str(resolved), parsed, samples, seed, force)


def load_sweep(path: str | Path, *, axes: dict[str, Any] | None = None, overrides: Sequence[str] = (),
               samples: int | None = None, seed: int | None = None, force: bool = False) -> Sweep:
    """Read a sweep YAML; keyword arguments (the CLI flags) add axes and overrides or replace values."""
    path = Path(path)
    raw = read_yaml(path) if path.exists() else None
    if raw is None:
        raise SweepError(f"{path}: sweep file not found")
    try:
        spec = _SweepFile.model_validate(raw)
    except ValidationError as exc:
        raise SweepError("\n".join(f"{path}: {key}: {msg}" for key, msg in pydantic_problems(exc, "", _SweepFile))) from None
    fixed = [f"{k}={_yaml_text(v)}" for k, v in spec.set.items()] + list(overrides)
    return make_sweep(
        spec.scenario, axes={**spec.axes, **(axes or {})}, overrides=fixed,
        samples=spec.samples if samples is None else samples, seed=spec.seed if seed is None else seed,
        force=spec.force or force, source=str(path), base_dir=path.parent,
    )


def _yaml_text(value: Any) -> str:
    """``value`` as YAML text that parses back to the same value (an override's right-hand side)."""
    return dump_yaml(value, default_flow_style=True).strip()


# ---------------------------------------------------------------------------------------------
# cases


@dataclass(frozen=True)
class Case:
    """One run: its index, the axis values (``start`` included), and its scenario or why it is invalid."""

    index: int
    params: dict[str, Any]
    scenario: Scenario | None
    error: str | None = None
    #: for tasks with cases of their own (the goalkeeper's shots): which one (a ``task_case`` column)
    task_case: int | None = None

    @property
    def start(self) -> Pose:
        return Pose(*self.params["start"])


def cases(sweep: Sweep) -> list[Case]:
    """Every case of the sweep, in order: grid points, then random samples, then starts."""
    grid = [a for a in sweep.axes if a.values is not None and a.path != "start"]
    random_axes = [a for a in sweep.axes if a.draw is not None]
    start_axis = next((a for a in sweep.axes if a.path == "start"), None)
    base = validate(copy.deepcopy(sweep.base_raw), sweep.origin, force=sweep.force)
    own = TASKS.get(base.task.type).case_count(base.task.params)  # shots: each start runs every shot
    if start_axis is not None:
        pairs = [(list(s), k) for s in start_axis.values for k in (range(own) if own is not None else [None])]
    else:
        pairs = [(list(s), k if own is not None else None) for k, s in enumerate(base.starts)]
    rng = np.random.default_rng(sweep.seed)
    draws = [{a.path: a.draw.draw(rng) for a in random_axes} for _ in range(sweep.samples)]

    out: list[Case] = []
    for point in itertools.product(*(a.values for a in grid)):
        for draw in draws:
            for start, task_case in pairs:
                params = {**dict(zip((a.path for a in grid), point)), **draw, "start": start}
                out.append(_case(sweep, len(out), params, task_case))
    return out


def _case(sweep: Sweep, index: int, params: dict[str, Any], task_case: int | None = None) -> Case:
    raw = copy.deepcopy(sweep.base_raw)
    try:
        apply_overrides(raw, [f"{path}={_yaml_text(value)}" for path, value in params.items()], sweep.origin)
        return Case(index, params, validate(raw, sweep.origin, force=sweep.force), task_case=task_case)
    except ScenarioError as exc:
        return Case(index, params, None, str(exc), task_case=task_case)


# ---------------------------------------------------------------------------------------------
# running one case (in a worker) and the rows


def run_one(scenario: Scenario, start: Pose, task_case: int | None = None) -> dict[str, Any]:
    """Run one case and return the outcome part of its row. Never raises: a crash is a row."""
    from wmrsim.runner import run_case

    try:
        case = run_case(scenario, start) if task_case is None else run_case(scenario, start, case=task_case)
    except Exception as exc:  # a case that crashes is recorded, and the sweep carries on
        return {"status": "error", "passed": False, "failed": "", "error": f"{type(exc).__name__}: {exc}",
                "time": None, "metrics": {}}
    return {"status": case.status, "passed": case.passed, "failed": ",".join(case.failed),
            "error": case.reason, "time": case.time, "metrics": case.metrics}


def make_row(sweep_id: str, case: Case, outcome: dict[str, Any], metric_names: Sequence[str]) -> dict[str, Any]:
    """The results-file row of a case: its index, sweep, axis values, outcome and metrics.

    Strict JSON: a value that is not finite (an axis value of ``.nan``, a metric) is ``null``.
    """
    metrics = outcome.get("metrics", {})
    row: dict[str, Any] = {"case": case.index, "sweep": sweep_id, **case.params}
    if case.task_case is not None:
        row["task_case"] = case.task_case
    row.update({k: outcome[k] for k in ("status", "passed", "failed", "error", "time")})
    row.update({name: metrics.get(name) for name in metric_names})
    return json_safe(row)


def _invalid_outcome(case: Case) -> dict[str, Any]:
    return {"status": "error", "passed": False, "failed": "", "error": case.error, "time": None, "metrics": {}}


def _crashed_outcome(reason: str) -> dict[str, Any]:
    return {"status": "crashed", "passed": False, "failed": "", "error": reason, "time": None, "metrics": {}}


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def _row_problem(row: Any) -> str | None:
    """Why a parsed line is not a row that ``run_sweep`` writes, or None."""
    if not isinstance(row, dict):
        return f"expected a JSON object (a row), got {type(row).__name__}"
    case = row.get("case")
    if not isinstance(case, int) or isinstance(case, bool) or case < 0:
        return f"'case' must be a case index (an integer >= 0), got {case!r}"
    if row.get("status") not in STATUSES:
        return f"'status' must be one of {', '.join(STATUSES)}, got {row.get('status')!r}"
    if not isinstance(row.get("passed"), bool):
        return f"'passed' must be true or false, got {row.get('passed')!r}"
    for name, value in row.items():
        if name in METRICS and value is not None and (not isinstance(value, (int, float)) or isinstance(value, bool)):
            return f"metric {name!r} must be a number or null, got {value!r}"
    return None


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The complete rows of a results file (a last line cut short by a kill is ignored).

    Raises :class:`SweepError` (exit 2) for a file that is not a results file of ``run_sweep``.
    """
    rows: list[dict[str, Any]] = []
    if not path.exists():
        return rows
    if path.is_dir():
        raise SweepError(f"{path}: is a folder; expected a results file (JSON lines) written by wmrsim sweep")
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as exc:
        raise SweepError(f"{path}: cannot read the results file: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise SweepError(f"{path}: not a UTF-8 text file (byte offset {exc.start}); expected the JSON-lines "
                         "results file written by wmrsim sweep") from None
    lines = text.split("\n")
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line, parse_constant=_no_constant)
        except (ValueError, RecursionError):  # JSONDecodeError is a ValueError
            if number == len(lines):  # the line being written when the sweep was killed
                break
            raise SweepError(f"{path}: line {number} is not a JSON row") from None
        problem = _row_problem(row)
        if problem is not None:
            raise SweepError(f"{path}: line {number}: {problem}; is this a results file written by wmrsim sweep?")
        rows.append(row)
    return rows


def _prepare(path: Path, sweep_id: str, resume: bool) -> set[int]:
    """Cases already done (on resume); refuses a file of another sweep or one that would be overwritten."""
    if path.is_dir():
        raise SweepError(f"{path}: is a folder; give the results file's name (e.g. {path / 'results.jsonl'})")
    existing = next((p for p in path.parents if p.exists()), Path("."))
    if not existing.is_dir():
        raise SweepError(f"{path}: {existing} is a file, so the results file cannot be made")
    if not path.exists() or path.stat().st_size == 0:
        return set()
    if not resume:
        raise SweepError(f"{path}: results file exists; pass --resume to continue it, or choose another file")
    rows = read_rows(path)  # refuses a file that is not a results file before changing it
    text = path.read_bytes().decode("utf-8")
    if not text.endswith("\n"):  # drop the row a kill cut short, so appending starts a fresh line
        with path.open("r+") as f:
            f.truncate(len(text[: text.rfind("\n") + 1].encode()))
    rows = read_rows(path)
    other = [r for r in rows if r.get("sweep") != sweep_id]
    if other:
        raise SweepError(f"{path}: rows of another sweep (fingerprint {other[0].get('sweep')!r}, this one is "
                         f"{sweep_id!r}); the sweep or its base scenario changed, so start a new results file")
    return {r["case"] for r in rows}


class _Writer:
    """Appends rows to the results file, one flushed line each, as cases finish."""

    def __init__(self, path: Path, sweep: Sweep, metric_names: Sequence[str], progress: Any) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.file = path.open("a")
        self.sweep_id, self.metric_names, self.progress = sweep.fingerprint, metric_names, progress
        self.counts = dict.fromkeys(STATUSES, 0)

    def write(self, case: Case, outcome: dict[str, Any]) -> None:
        row = make_row(self.sweep_id, case, outcome, self.metric_names)
        self.file.write(json.dumps(row, allow_nan=False) + "\n")
        self.file.flush()
        self.counts[row["status"]] += 1
        if self.progress is not None:
            how = ("pass" if row["passed"] else "FAIL") if row["status"] == "ok" else row["status"]
            if row["status"] != "ok" and row["time"] is not None:
                how += f" at {row['time']:.3f} s"
            self.progress.item(f"case {case.index} ({_params_text(case.params)}): {how}",
                               failed=row["status"] != "ok")

    def close(self) -> None:
        self.file.close()
        if self.progress is not None:
            self.progress.close()


def _params_text(params: dict[str, Any]) -> str:
    """A case's axis values for its progress line: ``controller.k_rho=2, start=(1.00, 0.00, 0.00)``."""
    def text(value: Any) -> str:
        if isinstance(value, float):
            return f"{value:.4g}"
        if isinstance(value, (list, tuple)) and all(isinstance(v, (int, float)) for v in value):
            return "(" + ", ".join(f"{v:.2f}" for v in value) + ")"
        return str(value)

    return ", ".join(f"{k}={text(v)}" for k, v in params.items())


def _progress(total: int, initial: int, enabled: bool) -> Any:
    """None, or a :class:`wmrsim.bench.Progress` over the sweep's cases (``initial`` of them done): on
    a terminal with tqdm a bar, elsewhere one line per case as it finishes (on stderr)."""
    if not enabled:
        return None
    from wmrsim.bench import Progress

    return Progress("sweep", unit="case").start(total, done=initial)


# ---------------------------------------------------------------------------------------------
# backends


def _run_local(todo: list[Case], writer: _Writer, workers: int) -> None:
    """A process pool with at most ``workers`` cases in flight, so a dying worker takes few with it."""
    from concurrent.futures import FIRST_COMPLETED, wait
    from concurrent.futures.process import BrokenProcessPool

    from wmrsim.parallel import process_pool, stop

    queue: Iterator[Case] = iter(todo)
    pool = process_pool(workers)
    in_flight: dict[Any, Case] = {}
    try:
        while True:
            while len(in_flight) < workers and (case := next(queue, None)) is not None:
                in_flight[pool.submit(run_one, case.scenario, case.start, case.task_case)] = case
            if not in_flight:
                break
            finished, _ = wait(in_flight, return_when=FIRST_COMPLETED)
            broken = []
            for future in finished:
                case = in_flight.pop(future)
                try:
                    writer.write(case, future.result())
                except BrokenProcessPool:
                    broken.append(case)
            if broken:  # a worker died: rerun each case it may have held alone, to find the culprit
                broken += list(in_flight.values())
                in_flight.clear()
                pool.shutdown(wait=True, cancel_futures=True)
                for case in broken:
                    writer.write(case, _run_isolated(case))
                pool = process_pool(workers)
    except KeyboardInterrupt:  # Ctrl-C: the rows written stay (--resume continues them); stop the rest now
        stop(pool)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _run_isolated(case: Case) -> dict[str, Any]:
    from concurrent.futures.process import BrokenProcessPool

    from wmrsim.parallel import process_pool

    with process_pool(1) as pool:
        try:
            return pool.submit(run_one, case.scenario, case.start, case.task_case).result()
        except BrokenProcessPool:
            return _crashed_outcome("the worker process died running this case (a crash or out of memory)")


def _run_ray(todo: list[Case], writer: _Writer, workers: int | None, address: str | None) -> None:
    """Ray tasks, one per case; ``ray.init()`` starts a local instance unless ``address`` names a cluster."""
    from wmrsim.parallel import ray_session

    with ray_session(address=address, workers=workers, error=SweepError) as ray:
        task = ray.remote(num_cpus=1, max_retries=0)(run_one)
        pending = {task.remote(case.scenario, case.start, case.task_case): case for case in todo}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                case = pending.pop(ref)
                try:
                    outcome = ray.get(ref)
                except ray.exceptions.RayError as exc:
                    outcome = _crashed_outcome(f"ray task failed: {type(exc).__name__}: {str(exc).splitlines()[0]}")
                writer.write(case, outcome)


@dataclass(frozen=True)
class SweepRun:
    """What one ``run_sweep`` call did: cases in the sweep, skipped (already done), and rows by status."""

    total: int
    skipped: int
    counts: dict[str, int]


def run_sweep(
    sweep: Sweep,
    results: str | Path,
    *,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    resume: bool = False,
    progress: bool = True,
) -> SweepRun:
    """Run the sweep's cases not yet in ``results``, appending one row per case as it finishes."""
    from wmrsim.parallel import default_workers

    if backend not in ("local", "ray"):
        raise SweepError(f"unknown backend {backend!r}; expected local or ray")
    path = Path(results)
    all_cases = cases(sweep)
    if all(c.scenario is None for c in all_cases):
        raise SweepError(f"every case of the sweep is invalid; the first: {all_cases[0].error}")
    done = _prepare(path, sweep.fingerprint, resume)
    existed = path.exists()
    todo = [c for c in all_cases if c.index not in done]
    base = validate(copy.deepcopy(sweep.base_raw), sweep.origin, force=sweep.force)
    writer = _Writer(path, sweep, TASKS.get(base.task.type).metrics, _progress(len(all_cases), len(done), progress))
    try:
        for case in todo:
            if case.scenario is None:
                writer.write(case, _invalid_outcome(case))
        runnable = [c for c in todo if c.scenario is not None]
        if backend == "ray":
            _run_ray(runnable, writer, workers, address)
        elif runnable:
            _run_local(runnable, writer, min(workers or default_workers(), len(runnable)))
    finally:
        writer.close()
        if not existed and path.exists() and path.stat().st_size == 0:  # stopped before its first row
            path.unlink()
    return SweepRun(len(all_cases), len(done), writer.counts)


# ---------------------------------------------------------------------------------------------
# summarize


#: the error metric summarize ranks by, when it is not named: the first a row has
PREFERRED_METRICS = ("rms_position_error", "rms_cross_track_error", "final_position_error", "max_cross_track_error")


def _columns(rows: list[dict[str, Any]]) -> tuple[list[str], list[str]]:
    """(axis columns, metric columns), in the order the rows first have them."""
    keys: dict[str, None] = {}
    for row in rows:
        keys.update(dict.fromkeys(row))
    metrics = [k for k in keys if k in METRICS]
    axes = [k for k in keys if k not in ROW_KEYS and k not in METRICS]
    return axes, metrics


def _sort_key(value: float | None, lower_is_better: bool) -> tuple[bool, float]:
    """Best first: a missing value (never settled, diverged, crashed) is the worst."""
    if value is None:
        return (True, 0.0)
    return (False, value if lower_is_better else -value)


def cvar(values: Iterable[float | None], *, alpha: float = 0.5, lower_is_better: bool = True) -> float:
    """Mean of the worst ``alpha`` fraction of the values (CVaR); inf if a missing value is among them."""
    ordered = sorted(values, key=lambda v: _sort_key(v, lower_is_better), reverse=True)
    if not ordered:
        return math.nan
    worst = ordered[: max(1, math.ceil(alpha * len(ordered)))]
    if any(v is None for v in worst):
        return math.inf if lower_is_better else -math.inf
    return float(np.mean(worst))


def _label(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return "(" + ", ".join(_label(v) for v in value) + ")"
    return str(value)


def _groups(rows: list[dict[str, Any]], axis: str, bins: int) -> list[tuple[str, list[dict[str, Any]]]]:
    """Rows grouped by an axis value; a numeric axis with many distinct values (a random draw) in quantile bins."""
    values = [r.get(axis) for r in rows]
    distinct = {json.dumps(v) for v in values}
    if len(distinct) > bins and all(_number(v) for v in values):
        edges = np.quantile(np.asarray(values, dtype=float), np.linspace(0, 1, bins + 1))
        which = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, bins - 1)
        return [(f"[{edges[b]:.4g}, {edges[b + 1]:.4g}]", [r for r, w in zip(rows, which) if w == b])
                for b in range(bins) if np.any(which == b)]
    groups: dict[str, list[dict[str, Any]]] = {}
    for row, value in zip(rows, values):
        groups.setdefault(_label(value), []).append(row)
    return list(groups.items())


def summarize(rows: list[dict[str, Any]], *, metric: str | None = None, alpha: float = 0.5,
              top: int = 5, bins: int = 4) -> dict[str, Any]:
    """Best and worst cases, per-axis aggregates and CVaR_alpha of one error metric."""
    if not rows:
        raise SweepError("no rows to summarize")
    axes, metrics = _columns(rows)
    if metric is None:
        metric = next((m for m in PREFERRED_METRICS if m in metrics), metrics[0] if metrics else None)
    if metric not in metrics:
        raise SweepError(f"metric {metric!r} is not in the results; they have: {', '.join(metrics)}")
    lower = METRICS.get(metric).lower_is_better

    def value(row: dict[str, Any]) -> float | None:
        return row.get(metric) if row.get("status") == "ok" else None

    ranked = sorted(rows, key=lambda r: _sort_key(value(r), lower))
    brief = lambda r: {"case": r["case"], "status": r["status"], "passed": r["passed"], metric: value(r),  # noqa: E731
                       **{a: r.get(a) for a in axes}}
    varying = [a for a in axes if len({json.dumps(r.get(a)) for r in rows}) > 1]
    per_axis = {}
    for axis in varying:
        per_axis[axis] = [
            {"value": label, "n": len(group), "ok": sum(r["status"] == "ok" for r in group),
             "passed": sum(bool(r["passed"]) for r in group),
             "mean": _mean([value(r) for r in group]),
             "worst": value(max(group, key=lambda r: _sort_key(value(r), lower))),
             "cvar": cvar([value(r) for r in group], alpha=alpha, lower_is_better=lower)}
            for label, group in _groups(rows, axis, bins)
        ]
    return {
        "metric": metric, "lower_is_better": lower, "alpha": alpha, "n": len(rows),
        "status": {s: sum(r["status"] == s for r in rows) for s in STATUSES},
        "passed": sum(bool(r["passed"]) for r in rows),
        "mean": _mean([value(r) for r in rows]),
        "cvar": cvar([value(r) for r in rows], alpha=alpha, lower_is_better=lower),
        "best": [brief(r) for r in ranked[:top]],
        "worst": [brief(r) for r in reversed(ranked[-top:])],
        "axes": per_axis,
    }


def _mean(values: list[float | None]) -> float | None:
    """Mean of the values that exist (None when none does)."""
    present = [v for v in values if v is not None]
    return float(np.mean(present)) if present else None


def format_summary(summary: dict[str, Any]) -> str:
    """The summary as readable tables."""
    metric, pct = summary["metric"], round(100 * summary["alpha"])

    def fmt(v: Any) -> str:
        if v is None:
            return "-"
        if isinstance(v, float):
            return "inf" if math.isinf(v) else f"{v:.4g}"
        return _label(v)

    def table(header: list[str], rows: list[list[str]]) -> list[str]:
        widths = [max(len(h), *(len(r[j]) for r in rows)) for j, h in enumerate(header)]
        line = lambda cells: "  ".join(c.ljust(w) for c, w in zip(cells, widths)).rstrip()  # noqa: E731
        return [line(header), line(["-" * w for w in widths]), *map(line, rows)]

    counts = ", ".join(f"{n} {s}" for s, n in summary["status"].items() if n)
    out = [f"{summary['n']} cases ({counts}), {summary['passed']} passed their score",
           f"{metric} ({'lower' if summary['lower_is_better'] else 'higher'} is better): mean {fmt(summary['mean'])}, "
           f"CVaR{pct} (mean of the worst {pct}%) {fmt(summary['cvar'])}", ""]
    axis_names = [k for k in summary["best"][0] if k not in ("case", "status", "passed", metric)]
    for title in ("best", "worst"):
        out.append(f"{title} cases:")
        out += table(["case", "status", metric, *axis_names],
                     [[str(r["case"]), r["status"], fmt(r[metric]), *(fmt(r.get(a)) for a in axis_names)]
                      for r in summary[title]])
        out.append("")
    for axis, groups in summary["axes"].items():
        out.append(f"by {axis}:")
        out += table([axis, "n", "ok", "passed", "mean", "worst", f"CVaR{pct}"],
                     [[g["value"], str(g["n"]), str(g["ok"]), str(g["passed"]), fmt(g["mean"]), fmt(g["worst"]),
                       fmt(g["cvar"])] for g in groups])
        out.append("")
    return "\n".join(out).rstrip()
