"""The closed loop's profile: where one case's ``ClosedLoop.run`` spends its time, by function.

Runs the scenario's first case once untimed (numba's one-time load, where the kernel applies), then
once under ``cProfile`` and prints the ``--top`` functions by own time, with the loop's wall time and
raw ``mj_step``'s on the same model (``wmrsim.throughput.raw_steps_per_second``) for scale. Usage:
``python scripts/profile_loop.py SCENARIO [SCENARIO ...] [--top 8] [--set KEY=VALUE]``. Run it in an
old checkout too (``git worktree add /tmp/old REV``, then ``PYTHONPATH=/tmp/old/src``) for a before
and after (docs/performance.md, "Profiles").
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import wmrsim  # noqa: E402
from wmrsim.runner import ClosedLoop  # noqa: E402
from wmrsim.throughput import raw_steps_per_second  # noqa: E402


def profile(name: str, *, top: int, overrides: list[str]) -> str:
    scenario = wmrsim.load_scenario(name, overrides=overrides)
    ClosedLoop(scenario, scenario.starts[0]).run()  # warm-up
    loop = ClosedLoop(scenario, scenario.starts[0])
    began = time.perf_counter()
    traj, _ = loop.run()
    wall = time.perf_counter() - began
    steps = len(traj) - 1
    raw = raw_steps_per_second(scenario, steps=min(steps, 5000))
    loop = ClosedLoop(scenario, scenario.starts[0])
    profiler = cProfile.Profile()
    profiler.enable()
    loop.run()
    profiler.disable()
    out = io.StringIO()
    pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(top)
    table = "\n".join(line for line in out.getvalue().splitlines()
                      if line.strip() and not line.lstrip().startswith(("Ordered by", "List reduced")))
    kernel = "kernel" if getattr(loop, "_kernel", None) is not None else "Python path"
    return (f"{name}: {steps} steps in {wall:.2f} s = {steps / wall:.0f} steps/s, raw mj_step {raw:.0f}/s: "
            f"loop/raw {steps / wall / raw:.3f} ({kernel})\n{table}\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="+")
    parser.add_argument("--top", type=int, default=8)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    for name in args.scenarios:
        print(profile(name, top=args.top, overrides=args.set))


if __name__ == "__main__":
    main()
