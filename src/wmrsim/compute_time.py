"""Compute time: the wall time each controller ``command()`` call took, measured and reported.

:meth:`wmrsim.runner.ClosedLoop.run` times every ``command()`` call with ``time.perf_counter``;
:func:`summary` reduces one case's calls to four figures and :func:`combine` the cases' figures to
the scenario's:

- ``controller_time_mean`` [s]: the mean wall time of a call (None without a call),
- ``controller_time_max`` [s]: the longest call (None without a call),
- ``deadline_misses`` [-]: the calls that took longer than the control period,
- ``calls`` [-]: how many calls were timed (one per control instant the case reached).

These are wall-clock figures of this machine (its CPU, its load, the Python build), not
reproducible from one run to the next, so they are reported beside ``wall_time_s``, outside
``metrics``, and never scored: the bench never compares them with its baseline, and a scenario's
``score:`` refuses them (:data:`NAMES_REFUSED_IN_SCORE`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

#: the figures of one summary, in the order :func:`summary` writes them
NAMES = ("controller_time_mean", "controller_time_max", "deadline_misses", "calls")
#: the figures a scenario's ``score:`` may not bound (``calls`` is no figure of merit either way)
NAMES_REFUSED_IN_SCORE = ("controller_time_mean", "controller_time_max", "deadline_misses")


def summary(times: Sequence[float], period: float) -> dict[str, Any]:
    """The figures of one case's calls: ``times`` [s] each call's wall time, ``period`` [s] the control period.

    ``controller_time_mean`` and ``controller_time_max`` [s] are None when nothing was called;
    ``deadline_misses`` counts the calls strictly longer than ``period``.
    """
    if period <= 0:
        raise ValueError(f"the control period must be positive, got {period!r} s")
    calls = len(times)
    return {
        "controller_time_mean": sum(times) / calls if calls else None,
        "controller_time_max": max(times) if calls else None,
        "deadline_misses": sum(1 for t in times if t > period),
        "calls": calls,
    }


def combine(summaries: Iterable[dict[str, Any] | None]) -> dict[str, Any] | None:
    """The scenario's figures from its cases' :func:`summary` results: the mean [s] weighted by
    ``calls``, the largest maximum [s], the sum of the misses and of the calls.

    A case without figures (None: one scored without a controller loop, as ``wmrsim.env`` does)
    is left out; None when no case has figures.
    """
    present = [s for s in summaries if s is not None]
    if not present:
        return None
    calls = sum(s["calls"] for s in present)
    timed = [s for s in present if s["calls"]]
    return {
        "controller_time_mean": sum(s["controller_time_mean"] * s["calls"] for s in timed) / calls if calls else None,
        "controller_time_max": max(s["controller_time_max"] for s in timed) if timed else None,
        "deadline_misses": sum(s["deadline_misses"] for s in present),
        "calls": calls,
    }


def milliseconds(value: float | None) -> str:
    """A time [s] as compact milliseconds for tables: three digits (``0.0213``, ``12.5``), whole
    milliseconds from 100 ms on (``1000``); ``-`` for None."""
    if value is None:
        return "-"
    ms = value * 1e3
    return f"{ms:.0f}" if abs(ms) >= 100 else f"{ms:.3g}"


__all__ = ["NAMES", "NAMES_REFUSED_IN_SCORE", "combine", "milliseconds", "summary"]
