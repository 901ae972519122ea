"""Tune the polar_pose gains (k_rho, k_alpha, k_beta) on ``parking`` through wmrsim.env, numpy only.

A (mu, lambda) evolution strategy in log-gain space, with the stability conditions of the polar law
(k_rho > 0, k_beta < 0, k_alpha - k_rho > 0; Siegwart & Nourbakhsh ch. 3, after Aicardi et al. 1995
and Astolfi 1999) built into the parametrization:

    k_rho = exp(u0),  k_alpha = k_rho + exp(u1),  k_beta = -exp(u2).

Each candidate drives the env (action="twist", the scenario's own limits, command shaping and
computed-torque inner loop) from every start pose of the scenario, one episode each; its fitness
is the mean episode return, minus the sum over control periods of the mean pose error
(|p - p_goal| + 0.4 m/rad |theta error|). The best candidate so far (the seed gains first) is
kept. At the end the seed gains (3, 8, -1.5) and the best gains are both scored by
``env.result()``, the same scoring as ``wmrsim run``.

    python examples/tune_gains.py                  # 40 episodes: the seed and one generation (minutes)
    python examples/tune_gains.py --episodes 200   # the run reported in docs/env.md (6 generations)
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import wmrsim
from wmrsim.controllers import CONTROLLERS, Observation
from wmrsim.env import make
from wmrsim.kinematics import Pose, Twist

SEED_GAINS = (3.0, 8.0, -1.5)


def to_gains(u: np.ndarray) -> tuple[float, float, float]:
    """(k_rho, k_alpha, k_beta) [1/s] from log-space u: always inside the stability conditions."""
    k_rho = math.exp(u[0])
    return k_rho, k_rho + math.exp(u[1]), -math.exp(u[2])


def to_u(gains: tuple[float, float, float]) -> np.ndarray:
    k_rho, k_alpha, k_beta = gains
    return np.log([k_rho, k_alpha - k_rho, -k_beta])


def episode(env, gains: tuple[float, float, float], case: int) -> float:
    """One episode from start ``case`` with a polar_pose controller of ``gains``; its return."""
    controller_type = CONTROLLERS.get("polar_pose")
    controller = controller_type(controller_type.Params(k_rho=gains[0], k_alpha=gains[1], k_beta=gains[2]))
    ts = env.reset(case=case)
    controller.reset(env.controller_context)
    total = 0.0
    while not ts.last():
        o = ts.observation  # the flat observation holds all a pose controller needs
        obs = Observation(t=float(o["time"][0]), pose=Pose(*o["pose"]), twist=Twist(*o["twist"]), goal=Pose(*o["goal"]))
        ts = env.step(np.array(controller.command(obs, obs.t)))
        total += ts.reward
    return total


def evaluate(env, gains: tuple[float, float, float], *, score: bool = False) -> dict:
    """Every case: the mean return and, with ``score``, the benchmark's score from env.result()
    (worst over cases, as ``wmrsim run`` aggregates)."""
    returns, results = [], []
    for case in range(env.n_cases):
        returns.append(episode(env, gains, case))
        if score:
            results.append(env.result())
    out = {"mean_return": float(np.mean(returns))}
    if score:
        def worst(name: str) -> float:
            return max(math.inf if r.metrics[name] is None else r.metrics[name] for r in results)

        out.update(passed=sum(r.passed for r in results), final_position_error=worst("final_position_error"),
                   final_heading_error=worst("final_heading_error"), settling_time=worst("settling_time"),
                   effort=worst("effort"))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="parking", help="a pose scenario with the polar_pose controller")
    parser.add_argument("--episodes", type=int, default=40,
                        help="episodes of search, the seed gains' included (default 40: the seed and one generation)")
    parser.add_argument("--population", type=int, default=4, help="candidates per generation (lambda)")
    parser.add_argument("--sigma", type=float, default=0.3, help="initial step in log-gain space")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    scenario = wmrsim.load_scenario(args.scenario)
    env = make(scenario, case=0)
    rng = np.random.default_rng(args.seed)
    began = time.perf_counter()
    seed_score = evaluate(env, SEED_GAINS, score=True)
    mean, sigma = to_u(SEED_GAINS), args.sigma
    mu = max(1, args.population // 2)
    weights = np.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
    weights /= weights.sum()
    best_u, best_fit, used = mean.copy(), seed_score["mean_return"], env.n_cases
    print(f"seed gains {SEED_GAINS}: mean return {best_fit:.2f} ({time.perf_counter() - began:.0f} s)")
    generation = 0
    while used + args.population * env.n_cases <= args.episodes:
        candidates = mean + sigma * rng.standard_normal((args.population, 3))
        fitness = np.array([evaluate(env, to_gains(u))["mean_return"] for u in candidates])
        used += args.population * env.n_cases
        order = np.argsort(-fitness)
        if fitness[order[0]] > best_fit:
            best_fit, best_u = float(fitness[order[0]]), candidates[order[0]].copy()
        mean = weights @ candidates[order[:mu]]
        sigma *= 0.9
        generation += 1
        k = to_gains(best_u)
        print(f"generation {generation}: {used} episodes, best {best_fit:.2f} at k = ({k[0]:.3f}, {k[1]:.3f}, "
              f"{k[2]:.3f}), sigma {sigma:.3f}, {time.perf_counter() - began:.0f} s")
    search_time = time.perf_counter() - began

    tuned = to_gains(best_u)
    rows = [("seed", SEED_GAINS, seed_score), ("tuned", tuned, evaluate(env, tuned, score=True))]
    print(f"\nsearch: {used} episodes in {search_time:.0f} s; both gains on all {env.n_cases} cases, scored by env.result():")
    print(f"{'gains':>6}  {'k_rho':>6} {'k_alpha':>7} {'k_beta':>7}  {'mean return':>11}  {'passed':>6}  "
          f"{'final pos [m]':>13}  {'final head [rad]':>16}  {'settling [s]':>12}  {'effort':>8}")
    for label, k, s in rows:
        print(f"{label:>6}  {k[0]:6.3f} {k[1]:7.3f} {k[2]:7.3f}  {s['mean_return']:11.2f}  "
              f"{s['passed']:>3}/{env.n_cases:<2}  {s['final_position_error']:13.2e}  {s['final_heading_error']:16.2e}  "
              f"{s['settling_time']:12.2f}  {s['effort']:8.3f}")


if __name__ == "__main__":
    main()
