"""Tune the polar_pose gains (k_rho, k_alpha, k_beta) of a pose scenario through wmrsim.env, numpy only.

A compass (pattern) search in log-gain space, with the stability conditions of the polar law
(k_rho > 0, k_beta < 0, k_alpha - k_rho > 0; Siegwart & Nourbakhsh ch. 3, after Aicardi et al. 1995
and Astolfi 1999) built into the parametrization:

    k_rho = exp(u0),  k_alpha = k_rho + exp(u1),  k_beta = -exp(u2).

The score of a set of gains is the mean episode return over every start pose of the scenario:
each episode drives the env (action="twist": the scenario's own limits, command shaping and
computed-torque inner loop) with a polar_pose controller of those gains, and its return is minus
the sum over control periods of the mean pose error (|p - p_goal| + 0.4 m/rad |theta error|).
Each sweep scores the six neighbours u +- step e_i of the best point so far and moves to the best
of them if it beats that point, else halves the step. The search starts at the scenario's own
gains (parking: Siegwart & Nourbakhsh's (3, 8, -1.5)) and the best point only ever improves, so
the tuned gains are never worse than the defaults on this score; when no neighbour beats the
defaults at any step, the script says so. At the end both are scored by ``env.result()``, the
scoring of ``wmrsim run``.

    python examples/tune_gains.py                    # parking, 2 sweeps (about 30 s on 2 idle cores)
    python examples/tune_gains.py --sweeps 6         # further (docs/env.md)
    python examples/tune_gains.py --set duration=4   # a shorter problem

Exit status: 0 when it ran (the improvement, or that there is none, is printed), 2 on bad input.
"""
# (no ``from __future__ import annotations``: the dataclass below must build when the file is loaded
# by path, outside sys.modules, as tests/test_env*.py load it)

import argparse
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

import wmrsim
from wmrsim.controllers import CONTROLLERS, Observation
from wmrsim.env import make
from wmrsim.kinematics import Pose, Twist

Gains = tuple[float, float, float]

#: parking's gains (Siegwart & Nourbakhsh ch. 3); the search starts at the scenario's own gains
SEED_GAINS: Gains = (3.0, 8.0, -1.5)


def to_gains(u: np.ndarray) -> Gains:
    """(k_rho, k_alpha, k_beta) [1/s] from log-space u: always inside the stability conditions."""
    k_rho = math.exp(u[0])
    return k_rho, k_rho + math.exp(u[1]), -math.exp(u[2])


def to_u(gains: Gains) -> np.ndarray:
    k_rho, k_alpha, k_beta = gains
    return np.log([k_rho, k_alpha - k_rho, -k_beta])


def scenario_gains(scenario: wmrsim.Scenario) -> Gains:
    p = scenario.controller.params
    return float(p.k_rho), float(p.k_alpha), float(p.k_beta)


def check_scenario(scenario: wmrsim.Scenario) -> None:
    """Refuse a scenario this example cannot tune (ValueError naming what is wrong)."""
    if scenario.controller.type != "polar_pose":
        raise ValueError(f"scenario {scenario.name!r}: controller.type is {scenario.controller.type!r}; "
                         "this example tunes polar_pose gains (try --scenario parking)")
    observed = set(make(scenario, case=0).observation_spec())
    if not {"pose", "goal"} <= observed:
        raise ValueError(f"scenario {scenario.name!r}: task {scenario.task.type!r} observes {sorted(observed)}; "
                         "this example needs a pose task (pose and goal)")


def episode(env, gains: Gains, case: int) -> float:
    """One episode from start ``case`` with a polar_pose controller of ``gains``; its return."""
    params = env.scenario.controller.params  # the scenario's other parameters (terminal phase) kept
    controller_type = CONTROLLERS.get("polar_pose")
    controller = controller_type(type(params)(**{**params.model_dump(), "k_rho": gains[0], "k_alpha": gains[1],
                                                 "k_beta": gains[2]}))
    ts = env.reset(case=case)
    controller.reset(env.controller_context)
    total = 0.0
    while not ts.last():
        o = ts.observation  # the flat observation holds all a pose controller needs
        obs = Observation(t=float(o["time"][0]), pose=Pose(*o["pose"]), twist=Twist(*o["twist"]), goal=Pose(*o["goal"]))
        ts = env.step(np.array(controller.command(obs, obs.t)))
        total += ts.reward
    return total


def _summary(result: Any) -> dict[str, Any]:
    return {"passed": bool(result.passed), **{name: result.metrics.get(name) for name in
            ("final_position_error", "final_heading_error", "settling_time", "effort")}}


# ----- episodes, in this process or in a pool of workers (one env each) ---------------------------
_ENV = None


def _start_worker(scenario: wmrsim.Scenario) -> None:
    global _ENV
    _ENV = make(scenario, case=0)


def _run(job: tuple[Gains, int, bool]) -> tuple[float, dict[str, Any] | None]:
    gains, case, score = job
    value = episode(_ENV, gains, case)
    return value, (_summary(_ENV.result()) if score else None)


class Episodes:
    """Runs (gains, case) episodes on ``workers`` processes (1: in this one)."""

    def __init__(self, scenario: wmrsim.Scenario, workers: int = 1) -> None:
        self.n_cases = len(scenario.starts)
        self.count = 0
        self._pool = ProcessPoolExecutor(workers, initializer=_start_worker, initargs=(scenario,)) if workers > 1 else None
        if self._pool is None:
            _start_worker(scenario)

    def returns(self, points: list[Gains], *, score: bool = False) -> list[tuple[float, list]]:
        """Each point's mean return over the cases (and with ``score`` each case's env.result() summary)."""
        jobs = [(gains, case, score) for gains in points for case in range(self.n_cases)]
        done = list(self._pool.map(_run, jobs) if self._pool is not None else map(_run, jobs))
        self.count += len(jobs)
        out = []
        for k in range(len(points)):
            chunk = done[k * self.n_cases:(k + 1) * self.n_cases]
            out.append((float(np.mean([value for value, _ in chunk])), [s for _, s in chunk]))
        return out

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)


# ----- the search -------------------------------------------------------------------------------
@dataclass
class SearchResult:
    """What :func:`search` found: returns are mean episode returns over the cases (higher is better)."""

    seed: Gains
    seed_return: float
    best: Gains
    best_return: float
    step: float  #: the log-space step at the end
    evaluations: int  #: distinct gain sets scored
    episodes: int
    history: list[tuple[int, Gains, float, float]] = field(default_factory=list)  #: (sweep, best, its return, step)
    seed_cases: list[dict[str, Any]] = field(default_factory=list)  #: the seed's env.result() summary per case
    flat: bool = False  #: every gain set scored returned exactly the seed's return: the score cannot see the gains

    @property
    def improved(self) -> bool:
        return self.best_return > self.seed_return

    @property
    def improvement(self) -> float:
        """How much higher the best return is than the seed's, relative to |seed return| [-]."""
        return (self.best_return - self.seed_return) / abs(self.seed_return) if self.seed_return else 0.0


def search(episodes: Episodes, seed: Gains, *, sweeps: int = 2, step: float = math.log(2.0),
           progress: Callable[[str], None] | None = None) -> SearchResult:
    """Compass search from ``seed``: ``sweeps`` sweeps of the 6 neighbours ``u +- step e_i`` of the best
    point (points already scored are not run again); move to the best neighbour if it beats the best
    point, else halve ``step``. The best return never decreases, so the result is never worse than the seed."""
    def key(u: np.ndarray) -> tuple[float, ...]:
        return tuple(np.round(u, 12))

    def score(points: list[np.ndarray]) -> list[float]:
        new = [u for u in points if key(u) not in scored]
        for u, (value, _) in zip(new, episodes.returns([to_gains(u) for u in new])):
            scored[key(u)] = value
        return [scored[key(u)] for u in points]

    best_u = to_u(seed)
    ((seed_return, seed_cases),) = episodes.returns([seed], score=True)  # scored by env.result() too
    scored: dict[tuple[float, ...], float] = {key(best_u): seed_return}
    best_return = seed_return
    history = [(0, seed, seed_return, step)]
    for sweep in range(1, sweeps + 1):
        neighbours = [best_u + sign * step * np.eye(3)[i] for i in range(3) for sign in (1.0, -1.0)]
        values = score(neighbours)
        k = int(np.argmax(values))
        if values[k] > best_return:
            best_u, best_return = neighbours[k], values[k]
        else:
            step /= 2.0
        history.append((sweep, to_gains(best_u), best_return, step))
        if progress is not None:
            g = to_gains(best_u)
            progress(f"sweep {sweep}: best {best_return:.2f} at k = ({g[0]:.3f}, {g[1]:.3f}, {g[2]:.3f}), "
                     f"next step x{math.exp(step):.3f}, {episodes.count} episodes")
    return SearchResult(seed, seed_return, to_gains(best_u), best_return, step, len(scored), episodes.count, history,
                        seed_cases, flat=len(scored) > 1 and all(v == seed_return for v in scored.values()))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="parking", help="a pose scenario with the polar_pose controller")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="overrides",
                        help="override a scenario field, as wmrsim run --set (e.g. duration=4)")
    parser.add_argument("--sweeps", type=int, default=2, help="compass sweeps (default 2)")
    parser.add_argument("--step", type=float, default=2.0, help="initial step: a factor on each gain (default 2)")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                        help="processes running episodes (default: 2, or 1 on a 1-core machine)")
    args = parser.parse_args(argv)
    problems = []
    if args.sweeps < 0:
        problems.append(f"--sweeps: got {args.sweeps}: expected an integer >= 0")
    if not (math.isfinite(args.step) and args.step > 1.0):
        problems.append(f"--step: got {args.step}: expected a factor > 1")
    if args.workers < 1:
        problems.append(f"--workers: got {args.workers}: expected an integer >= 1")
    try:
        scenario = wmrsim.load_scenario(args.scenario, overrides=args.overrides)
        check_scenario(scenario)
    except ValueError as exc:  # a ScenarioError names the file (or the --set argument), the key and the expectation
        problems.append(str(exc))
    if problems:
        for problem in problems:
            print(f"tune_gains.py: {problem}", file=sys.stderr)
        return 2

    began = time.perf_counter()
    seed = scenario_gains(scenario)
    episodes = Episodes(scenario, workers=args.workers)
    try:
        print(f"{scenario.name}: compass search from the scenario's gains {seed}, {episodes.n_cases} case(s), "
              f"{args.workers} worker(s)")
        found = search(episodes, seed, sweeps=args.sweeps, step=math.log(args.step),
                       progress=lambda line: print(f"{line}, {time.perf_counter() - began:.0f} s", flush=True))
        search_time = time.perf_counter() - began
        rows = [("seed", found.seed), ("tuned", found.best)]
        tuned = episodes.returns([found.best], score=True)[0] if found.improved else (found.seed_return, found.seed_cases)
        scored = [(found.seed_return, found.seed_cases), tuned]
    finally:
        episodes.close()

    print(f"\nsearch: {found.evaluations} gain sets, {found.episodes} episodes in {search_time:.0f} s; "
          f"both gains on all {episodes.n_cases} cases, scored by env.result():")
    print(f"{'gains':>6}  {'k_rho':>6} {'k_alpha':>7} {'k_beta':>7}  {'mean return':>11}  {'passed':>6}  "
          f"{'final pos [m]':>13}  {'final head [rad]':>16}  {'settling [s]':>12}  {'effort':>8}")

    def worst(cases: list[dict], name: str) -> float:
        return max(math.inf if c[name] is None else c[name] for c in cases)

    for (label, k), (mean_return, cases) in zip(rows, scored):
        print(f"{label:>6}  {k[0]:6.3f} {k[1]:7.3f} {k[2]:7.3f}  {mean_return:11.2f}  "
              f"{sum(c['passed'] for c in cases):>3}/{episodes.n_cases:<2}  {worst(cases, 'final_position_error'):13.2e}  "
              f"{worst(cases, 'final_heading_error'):16.2e}  {worst(cases, 'settling_time'):12.2f}  "
              f"{worst(cases, 'effort'):8.3f}")
    if found.improved:
        print(f"\nthe tuned gains beat the scenario's gains by {found.best_return - found.seed_return:.2f} in mean "
              f"return ({100 * found.improvement:.1f} % less time-summed pose error)")
    elif args.sweeps == 0:
        print("\nno search (--sweeps 0): the tuned gains are the scenario's")
    elif found.flat:
        print(f"\nno gains beat the scenario's gains on this score: it does not depend on the gains here (all "
              f"{found.evaluations} gain sets returned {found.seed_return:.6g}), so no tuning can improve it")
    else:
        print(f"\nno gains beat the scenario's gains on this score: no compass neighbour was better, down to a "
              f"factor of {math.exp(found.step * 2):.3f} per gain, so the scenario's gains are a local optimum at "
              f"that resolution (more --sweeps search finer)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
