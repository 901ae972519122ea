"""Closed-loop throughput against raw MuJoCo, measured in one process on the same compiled model.

For each scenario (first case), one after the other in one process, the median over ``--repeat``
repetitions of physics steps/s of:

- ``raw``: a bare Python loop of ``mj_step`` with constant inputs (the physical limit;
  ``wmrsim.throughput.raw_steps_per_second``);
- ``loop``: ``ClosedLoop.run`` on the MuJoCo plant (controller at its period, command shaping,
  inner loop every physics step, divergence checks, recording), its world built before the clock
  starts as raw's is; with the compiled kernel (``wmrsim.compiled``) where it applies (after one
  untimed warm-up run, so numba's one-time load is not counted), and ``py/raw`` the same loop on
  the Python path, measured beside it;
- ``case``: ``wmrsim.runner.run_case`` (the loop, the kinematic twin and the metrics), per MuJoCo
  physics step, and ``twin``: the kinematic twin's wall time over the loop's in that case;
- ``dm_control``: the same model, controller and computed torque as a dm_control
  ``control.Environment`` task (``scripts/dm_control_reference.py``; torque-driven robots only).

Prints a table with the ratios to raw and the machine's load average, and writes
``benchmarks/throughput.json`` (``--output``). Usage:
``python scripts/throughput.py [SCENARIO ... | --all] [--repeat 5] [--inner-loop NAME] [--jit | --no-jit] [--output PATH]``
(``--jit``/``--no-jit`` set ``WMRSIM_JIT``: the optional compiled kernel, ``wmrsim.compiled``, on or off).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402

import wmrsim  # noqa: E402
from wmrsim.robots import ROBOTS  # noqa: E402
from wmrsim.robots.base import WHEEL_TORQUE  # noqa: E402
from wmrsim.runner import ClosedLoop, run_case  # noqa: E402
from wmrsim.throughput import raw_steps_per_second  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import dm_control_reference  # noqa: E402

DEFAULT_SCENARIOS = ("parking", "line_tracking", "circle_tracking", "car_line_tracking", "goalkeeper_arc")


def loop_steps_per_second(scenario: wmrsim.Scenario, *, jit: bool) -> tuple[float, int]:
    """The closed loop's physics steps/s, its world built before the clock starts (as raw's is);
    ``jit``: with the compiled kernel where it applies (WMRSIM_JIT), else the Python path."""
    os.environ["WMRSIM_JIT"] = "1" if jit else "0"
    loop = ClosedLoop(scenario, scenario.starts[0])
    began = time.perf_counter()
    traj, _ = loop.run()
    return (len(traj) - 1) / (time.perf_counter() - began), len(traj) - 1


def case_steps_per_second(scenario: wmrsim.Scenario) -> tuple[float, float]:
    """The whole case's physics steps/s, and the kinematic twin's time over the loop's."""
    began = time.perf_counter()
    case = run_case(scenario, scenario.starts[0])
    return case.sim_steps / (time.perf_counter() - began), case.twin_wall_time_s / case.loop_wall_time_s


def measure(name: str, *, repeat: int, inner_loop: str | None, jit: bool, overrides: tuple[str, ...] = ()) -> dict:
    overrides = [*([f"inner_loop.type={inner_loop}"] if inner_loop else []), *overrides]
    scenario = wmrsim.load_scenario(name, overrides=overrides)
    torque_only = all(kind == WHEEL_TORQUE for kind in ROBOTS.get(scenario.robot).input_kinds)
    loop, python, case, raw, ref, twin = [], [], [], [], [], []
    loop_steps_per_second(scenario, jit=jit)  # warm-up: the kernel's one-time load (numba's cache) is not timed
    steps = 0
    for _ in range(repeat):  # interleaved, so a load change affects every column alike
        rate, steps = loop_steps_per_second(scenario, jit=jit)
        loop.append(rate)
        raw.append(raw_steps_per_second(scenario, steps=steps))
        if jit:  # the Python path beside it
            python.append(loop_steps_per_second(scenario, jit=False)[0])
            os.environ["WMRSIM_JIT"] = "1"
        rate, share = case_steps_per_second(scenario)
        case.append(rate)
        twin.append(share)
        if torque_only and scenario.inner_loop.type == "computed_torque":
            ref.append(dm_control_reference.steps_per_second(scenario)[0])
    row = {"scenario": name, "robot": scenario.robot, "inner_loop": scenario.inner_loop.type, "steps": steps,
           "kernel": jit and ClosedLoop(scenario, scenario.starts[0])._kernel is not None,
           "raw": statistics.median(raw), "loop": statistics.median(loop), "case": statistics.median(case),
           "python_loop": statistics.median(python) if python else statistics.median(loop),
           "dm_control": statistics.median(ref) if ref else None, "twin_share": statistics.median(twin)}
    row["loop_ratio"] = row["loop"] / row["raw"]
    row["python_ratio"] = row["python_loop"] / row["raw"]
    row["case_ratio"] = row["case"] / row["raw"]
    row["over_dm_control"] = row["loop"] / row["dm_control"] if ref else None
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", default=list(DEFAULT_SCENARIOS),
                        help="scenario names (default: five of them); --all: every bundled one")
    parser.add_argument("--all", action="store_true", help="every bundled scenario")
    parser.add_argument("--inner-loop", default=None, help="override inner_loop.type")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scenario key, as `wmrsim run --set` (e.g. tyres.model=linear)")
    parser.add_argument("--repeat", type=int, default=5, help="repetitions; the median is reported")
    parser.add_argument("--output", type=Path, default=Path("benchmarks/throughput.json"))
    parser.add_argument("--jit", action=argparse.BooleanOptionalAction, default=None,
                        help="the compiled kernel on or off (sets WMRSIM_JIT); default: as the environment says")
    args = parser.parse_args()
    jit = args.jit if args.jit is not None else (os.environ.get("WMRSIM_JIT", "1") != "0"
                                                  and importlib.util.find_spec("numba") is not None)
    if args.all:
        args.scenarios = sorted(p.stem for p in (Path(__file__).resolve().parents[1] / "scenarios").glob("*.yaml"))
    load_before = os.getloadavg()
    rows = [measure(name, repeat=args.repeat, inner_loop=args.inner_loop, jit=jit, overrides=tuple(args.set))
            for name in args.scenarios]
    load_after = os.getloadavg()
    print(f"mujoco {mujoco.__version__}, wmrsim {wmrsim.__version__}, median of {args.repeat}, "
          f"load average {load_before[0]:.2f} before, {load_after[0]:.2f} after, {os.cpu_count()} cpus, "
          f"compiled kernel {'on where it applies' if jit else 'off'}")
    print(f"{'scenario':<34} {'raw/s':>9} {'loop/s':>9} {'loop/raw':>8} {'kernel':>6} {'py/raw':>7} {'case/s':>9} "
          f"{'case/raw':>8} {'twin':>6} {'dm_ctl/s':>9} {'loop/dm':>7}")
    for r in rows:
        ref = f"{r['dm_control']:9.0f} {r['over_dm_control']:7.2f}" if r["dm_control"] else f"{'-':>9} {'-':>7}"
        print(f"{r['scenario']:<34} {r['raw']:9.0f} {r['loop']:9.0f} {r['loop_ratio']:8.3f} "
              f"{'yes' if r['kernel'] else 'no':>6} {r['python_ratio']:7.3f} {r['case']:9.0f} {r['case_ratio']:8.3f} "
              f"{r['twin_share']:6.1%} {ref}")
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(json.dumps({
        "mujoco": mujoco.__version__, "wmrsim": wmrsim.__version__, "python": platform.python_version(),
        "machine": platform.machine(), "cpus": os.cpu_count(), "repeat": args.repeat,
        "jit": jit, "overrides": args.set,
        "load_average": {"before": load_before, "after": load_after}, "results": rows,
    }, indent=2) + "\n")
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
