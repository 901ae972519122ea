"""The words a run's reports use per case, and the scenario's aggregates, apart from the cases.

One place decides them for the run table (``cli.py``), the video caption (``render.py``), the
plots' legends (``plots.py``) and the HTML report (``report.py``), so that no report can call a
case something its own metrics contradict.

A case's verdict speaks of that case alone:

- ``DIVERGED``: the case did not run to its end;
- ``FAIL``: a bound that applies to each case (a metric scored per case) failed;
- the task's outcome word (the goalkeeper's ``SAVED`` or ``GOAL``, :meth:`Task.outcome`) when the
  task has one: its per-case bounds, if any, hold, and the outcome says what happened;
- ``pass``: every per-case bound holds;
- ``-``: no bound applies to a single case.

A score bound on a metric with its own aggregate (``reachable_save_rate``: the mean over the
cases) is the scenario's, not any case's: it is reported on its own line, with the aggregate's
value, how many cases it counts and the bound (:func:`aggregate_lines`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

DIVERGED, FAIL, PASS, NOT_SCORED = "DIVERGED", "FAIL", "pass", "-"


def _limits(bound: Any) -> tuple[float | None, float | None]:
    """(min, max) of a score bound: a ``scenario.Threshold`` or a ``{min: X, max: Y}`` mapping."""
    if isinstance(bound, Mapping):
        return bound.get("min"), bound.get("max")
    return bound.min, bound.max


def bound_text(bound: Any) -> str:
    """``<= 0.01``, ``>= 0.8`` or ``in [a, b]`` (values to 4 significant digits)."""
    low, high = _limits(bound)
    if low is not None and high is not None:
        return f"in [{low:.4g}, {high:.4g}]"
    return f"<= {high:.4g}" if high is not None else f">= {low:.4g}"


def passes(value: float | None, bound: Any) -> bool:
    """Whether ``value`` satisfies the bound (None and NaN never do): ``scenario.Threshold.passes``,
    for a mapping bound too."""
    from wmrsim.scenario import Threshold

    low, high = _limits(bound)
    return Threshold(max=high, min=low).passes(value)


def scored_per_case(name: str) -> bool:
    """Whether a bound on ``name`` applies to each case (metrics without their own aggregate)."""
    from wmrsim.metrics import METRICS, scored_per_case as per_case

    return per_case(name) if name in METRICS else True


def has_own_aggregate(name: str) -> bool:
    """Whether the scenario's value of ``name`` is its own aggregate (a rate), not the worst case."""
    from wmrsim.metrics import METRICS

    return name in METRICS and METRICS.get(name).aggregate is not None


def per_case_bounds(score: Mapping[str, Any] | None) -> list[str]:
    """The scored metrics whose bound applies to each case."""
    return [name for name in (score or {}) if scored_per_case(name)]


def outcome_word(outcome: str | None) -> str | None:
    """The first word of a task's outcome (``SAVED`` of ``SAVED (unreachable)``), or None."""
    return outcome.split()[0] if outcome else None


def case_verdict(case: Mapping[str, Any], score: Mapping[str, Any] | None, outcome: str | None = None) -> str:
    """The case's verdict (module docstring): DIVERGED, FAIL, the outcome word, pass or ``-``.

    ``case`` is a result JSON case entry (``status``, ``failed``); ``outcome`` the task's outcome
    for this case (:func:`case_outcomes`), if it has one.
    """
    if case.get("status", "ok") != "ok":
        return DIVERGED
    if case.get("failed"):
        return FAIL
    word = outcome_word(outcome)
    if word:
        return word
    return PASS if per_case_bounds(score) else NOT_SCORED


def _task(scenario: Any) -> Any:
    from wmrsim.tasks import TASKS

    return TASKS.get(scenario.task.type)(scenario.task.params)


def case_outcomes(scenario: Any, cases: Sequence[Mapping[str, Any] | None]) -> list[str | None]:
    """The task's outcome of each case (``GOAL (unreachable)``), None where it has none or no case."""
    task = _task(scenario)
    return [None if case is None else task.for_case(i).outcome(case.get("metrics", {}))
            for i, case in enumerate(cases)]


def case_labels(scenario: Any) -> tuple[str, list[str]] | None:
    """(column title, one label per case) for tasks whose cases have names (the goalkeeper's shots),
    else None. A task names them with ``case_noun`` and ``case_label``."""
    task = _task(scenario)
    noun = task.case_noun
    if not noun:
        return None
    return noun, [str(task.for_case(i).case_label) for i in range(len(scenario.starts))]


def tally(verdicts: Sequence[str]) -> str:
    """``8 pass``, ``7 pass, 1 FAIL``, ``12 SAVED, 4 GOAL``: the verdicts counted, in order of first
    appearance (DIVERGED and FAIL first)."""
    order = sorted(dict.fromkeys(verdicts), key=lambda v: (v not in (DIVERGED, FAIL), verdicts.index(v)))
    return ", ".join(f"{verdicts.count(v)} {'not scored per case' if v == NOT_SCORED else v}" for v in order)


@dataclass(frozen=True)
class AggregateLine:
    """One aggregate over a scenario's cases: the value, what it counts, and its bound if scored."""

    name: str
    value: float | None
    unit: str
    counted: str
    bound: Any = None

    @property
    def scored(self) -> bool:
        return self.bound is not None

    @property
    def passed(self) -> bool | None:
        """True or False for a scored aggregate, None for one that is only reported."""
        return passes(self.value, self.bound) if self.scored else None

    def text(self) -> str:
        """``reachable_save_rate = 0.9231 (12 of 13 cases), bound >= 0.8: PASS``."""
        shown = "none" if self.value is None else f"{self.value:.4g}"
        unit = f" {self.unit}" if self.unit and self.value is not None else ""
        counted = f" ({self.counted})" if self.counted else ""
        text = f"{self.name} = {shown}{unit}{counted}"
        if self.scored:
            text += f", bound {bound_text(self.bound)}{f' {self.unit}' if self.unit else ''}: "
            text += "PASS" if self.passed else "FAIL"
        return text


def _counted(values: Sequence[float | None], how: str) -> str:
    """What an aggregate counts: ``12 of 13 cases`` (a rate of 0/1 values, None left out), or
    ``worst of the 9 of 16 cases with a value``."""
    present = [v for v in values if v is not None]
    if how == "mean" and present and all(v in (0.0, 1.0) for v in present):
        return f"{int(sum(present))} of {len(present)} cases"
    if len(present) < len(values):
        return f"{how} of the {len(present)} of {len(values)} cases with a value"
    return f"{how} of {len(values)} cases"


def aggregate_lines(result: Mapping[str, Any], score: Mapping[str, Any] | None) -> list[AggregateLine]:
    """The result's metrics that are aggregates of their own (rates over the cases), the scored first.

    ``result`` is the result JSON (``metrics``: the scenario's values, ``cases``).
    """
    from wmrsim.metrics import METRICS

    score = score or {}
    metrics = result.get("metrics", {})
    names = [n for n in score if n in metrics and has_own_aggregate(n)]
    names += [n for n in metrics if has_own_aggregate(n) and n not in names]
    lines = []
    for name in names:
        unit = METRICS.get(name).unit
        values = [case.get("metrics", {}).get(name) for case in result.get("cases", [])]
        how = "worst" if "worst" in getattr(METRICS.get(name).aggregate, "__name__", "") else "mean"
        lines.append(AggregateLine(name, metrics.get(name), "" if unit == "-" else unit, _counted(values, how),
                                   score.get(name)))
    return lines


def aggregate_heading(result: Mapping[str, Any], lines: Sequence[AggregateLine]) -> str:
    """The heading above the aggregate lines: whether the scenario is scored on them."""
    n = len(result.get("cases", []))
    if any(line.scored for line in lines):
        return f"scenario aggregate over the {n} case(s) (scored on the scenario, not per case):"
    return f"scenario aggregate over the {n} case(s) (not scored):"
