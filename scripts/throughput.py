"""Closed-loop throughput against raw MuJoCo, measured in one process on the same model.

Prints physics steps/s of (a) raw ``mj_step`` with constant inputs, (b) the closed loop of
``wmrsim.runner.simulate`` (controller + limits + inner loop + recording) on the MuJoCo plant, and
their ratio. Usage: ``python scripts/throughput.py [SCENARIO] [--inner-loop NAME] [--repeat N]``.
"""

from __future__ import annotations

import argparse
import time

import mujoco

import wmrsim
from wmrsim.robots import ROBOTS
from wmrsim.runner import simulate
from wmrsim.world import build_world


def raw_steps_per_second(scenario: wmrsim.Scenario, steps: int) -> float:
    robot = ROBOTS.get(scenario.robot)()
    world = build_world(robot, scenario.starts[0], timestep=scenario.timestep)
    world.data.ctrl[:] = 0.1
    began = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(world.model, world.data)
    return steps / (time.perf_counter() - began)


def closed_loop_steps_per_second(scenario: wmrsim.Scenario) -> tuple[float, int]:
    began = time.perf_counter()
    traj, _ = simulate(scenario, scenario.starts[0])
    return (len(traj) - 1) / (time.perf_counter() - began), len(traj) - 1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="parking")
    parser.add_argument("--inner-loop", default=None, help="override inner_loop.type")
    parser.add_argument("--repeat", type=int, default=3, help="best of N")
    args = parser.parse_args()
    overrides = [f"inner_loop.type={args.inner_loop}"] if args.inner_loop else []
    scenario = wmrsim.load_scenario(args.scenario, overrides=overrides)
    closed, steps = max(closed_loop_steps_per_second(scenario) for _ in range(args.repeat))
    raw = max(raw_steps_per_second(scenario, steps) for _ in range(args.repeat))
    print(f"scenario {scenario.name}, inner loop {scenario.inner_loop.type}, {steps} steps per run, "
          f"mujoco {mujoco.__version__}")
    print(f"raw mj_step:  {raw:12.0f} steps/s")
    print(f"closed loop:  {closed:12.0f} steps/s")
    print(f"ratio closed/raw: {closed / raw:.3f}")


if __name__ == "__main__":
    main()
