"""Start-up cost of the ``wmrsim`` command against ``python -c "import mujoco"``.

Each figure is the median wall time [s] of ``--repeat`` fresh subprocesses (default 5):

- ``import_mujoco``: ``python -c "import mujoco"``, the floor any MuJoCo tool pays;
- ``import_deps``: that plus pydantic and PyYAML, which validating any scenario needs (worlds are
  composed with mujoco's own ``MjSpec``): the floor of a run's start-up;
- ``import_cli``: ``python -c "import wmrsim.cli"`` (what ``wmrsim --help`` pays before argparse);
- ``help`` and ``list``: ``wmrsim --help`` and ``wmrsim list``;
- ``run``: ``wmrsim run SCENARIO --json`` (default ``parking``), and ``sim``, the simulation's own
  time read from its JSON (``wall_time_s + twin_wall_time_s``: world builds, both plants, scoring).

``overhead = run - sim`` (per run, then the median) is what the command costs beyond the
simulation: interpreter, imports, loading and checking the scenario, printing. The goal of issue 13
is ``overhead / import_mujoco <= 1.5``. Python must be able to read cached bytecode for the
figures to mean what a user sees: under ``PYTHONDONTWRITEBYTECODE=1`` an editable install
recompiles wmrsim's sources at every start (``--compile`` writes the cache once first). The
commands run the installed ``wmrsim`` script beside the interpreter (``python -m wmrsim.cli``
without one); the last line says whether wmrsim is an editable install (``pip install -e``) or a
regular one (``pip install .``, the quickstart's). Both gave the same figures here.

``--jit``: the same run in paired fresh processes with ``WMRSIM_JIT`` unset (the kernel where the
run pays for numba's load, ``wmrsim.compiled.worth_loading``) and ``WMRSIM_JIT=0``, and their ratio
(the goal of issue 29: <= 1.2 with ``wmrsim[jit]`` installed). ``--break-even D1,D2,...``: the run of
each duration D [s] with ``WMRSIM_JIT=1`` (the kernel however short) and ``0``, paired: where the
kernel's load stops costing more than it saves (``wmrsim.compiled.BREAK_EVEN_STEPS``).

Usage: ``python scripts/startup.py [--repeat 5] [--scenario parking] [--set KEY=VALUE ...]
[--compile] [--jit] [--break-even 0.5,1,2,4] [--output PATH]``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import statistics
import subprocess
import sys
import sysconfig
import time
from pathlib import Path


def _wall(cmd: list[str], env: dict[str, str]) -> tuple[float, str]:
    """Wall time [s] of one subprocess and its stdout; a failure (exit code >= 2) stops the script."""
    began = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    elapsed = time.perf_counter() - began
    if proc.returncode not in (0, 1):  # 1: the run completed and failed its score
        sys.exit(f"{' '.join(cmd)} exited {proc.returncode}:\n{proc.stderr}")
    return elapsed, proc.stdout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="subprocess runs per figure (default 5)")
    parser.add_argument("--scenario", default="parking", help="scenario for the run figure (default parking)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override, as for wmrsim run")
    parser.add_argument("--compile", action="store_true", help="write wmrsim's bytecode cache first")
    parser.add_argument("--jit", action="store_true", help="compare the run with WMRSIM_JIT unset and =0, paired")
    parser.add_argument("--break-even", metavar="D1,D2,...",
                        help="durations [s]: the run with WMRSIM_JIT=1 against =0 at each, paired")
    parser.add_argument("--output", type=Path, help="also write the figures as JSON here")
    args = parser.parse_args()
    if args.jit or args.break_even:
        _jit_figures(args)
        return

    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    py = sys.executable
    if args.compile:
        import compileall

        import wmrsim

        compileall.compile_dir(str(Path(wmrsim.__file__).parent), quiet=1)
    script = Path(py).parent / "wmrsim"
    wmrsim_cmd = [str(script)] if script.exists() else [py, "-m", "wmrsim.cli"]
    run_cmd = [*wmrsim_cmd, "run", args.scenario, "--json", *(x for kv in args.set for x in ("--set", kv))]
    commands = {
        "import_mujoco": [py, "-c", "import mujoco"],
        "import_deps": [py, "-c", "import mujoco, pydantic, yaml; from pydantic import BaseModel, Field"],
        "import_cli": [py, "-c", "import wmrsim.cli"],
        "help": [*wmrsim_cmd, "--help"],
        "list": [*wmrsim_cmd, "list"],
    }
    figures: dict[str, float] = {}
    for key, cmd in commands.items():
        figures[key] = statistics.median(_wall(cmd, env)[0] for _ in range(args.repeat))
    runs, sims = [], []
    for _ in range(args.repeat):
        elapsed, out = _wall(run_cmd, env)
        result = json.loads(out)
        runs.append(elapsed)
        sims.append(result["wall_time_s"] + result.get("twin_wall_time_s", 0.0))
    figures["run"] = statistics.median(runs)
    figures["sim"] = statistics.median(sims)
    figures["overhead"] = statistics.median(r - s for r, s in zip(runs, sims))
    figures["ratio"] = figures["overhead"] / figures["import_mujoco"]

    for key, label in (("import_mujoco", 'python -c "import mujoco"'),
                       ("import_deps", "  + pydantic, yaml (what a run cannot do without)"),
                       ("import_cli", 'python -c "import wmrsim.cli"'),
                       ("help", "wmrsim --help"), ("list", "wmrsim list"),
                       ("run", f"wmrsim {' '.join(run_cmd[len(wmrsim_cmd):])}"),
                       ("sim", "  of which the simulation (JSON wall_time_s + twin_wall_time_s)"),
                       ("overhead", "  run - simulation")):
        print(f"{figures[key]:8.3f} s  {label}")
    print(f"{figures['ratio']:8.2f}    (run - simulation) / import mujoco   (goal <= 1.5)")
    print(f"{figures['import_deps'] / figures['import_mujoco']:8.2f}    import of the dependencies / import mujoco")
    load = os.getloadavg()
    package = Path(importlib.util.find_spec("wmrsim").origin).parent
    cached = any(package.glob("__pycache__/cli.*.pyc"))
    editable = not str(package).startswith(sysconfig.get_paths()["purelib"])
    print(f"median of {args.repeat}; load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; "
          f"wmrsim bytecode cached: {'yes' if cached else 'no'}; "
          f"install: {'editable (from ' + str(package.parent) + ')' if editable else 'regular'}; "
          f"{platform.python_implementation()} {platform.python_version()}")
    if args.output:
        args.output.write_text(json.dumps({**figures, "repeat": args.repeat, "scenario": args.scenario,
                                           "overrides": args.set, "load_average": load,
                                           "bytecode_cached": cached, "editable_install": editable},
                                          indent=2) + "\n")


def _paired(cmd: list[str], envs: dict[str, dict[str, str]], repeat: int) -> dict[str, float]:
    """The median wall time [s] of ``cmd`` under each environment, the runs interleaved."""
    times: dict[str, list[float]] = {name: [] for name in envs}
    for _ in range(repeat):
        for name, env in envs.items():
            times[name].append(_wall(cmd, env)[0])
    return {name: statistics.median(t) for name, t in times.items()}


def _jit_figures(args: argparse.Namespace) -> None:
    """``--jit`` and ``--break-even``: paired runs with and without the compiled kernel."""
    base = {k: v for k, v in os.environ.items() if k != "WMRSIM_JIT"}
    base["MUJOCO_GL"] = base.get("MUJOCO_GL", "egl")
    script = Path(sys.executable).parent / "wmrsim"
    wmrsim_cmd = [str(script)] if script.exists() else [sys.executable, "-m", "wmrsim.cli"]
    out: dict[str, object] = {"repeat": args.repeat, "scenario": args.scenario, "load_average": os.getloadavg()}
    if args.jit:
        cmd = [*wmrsim_cmd, "run", args.scenario, "--json", *(x for kv in args.set for x in ("--set", kv))]
        t = _paired(cmd, {"auto": base, "off": {**base, "WMRSIM_JIT": "0"}}, args.repeat)
        print(f"{t['auto']:8.3f} s  WMRSIM_JIT unset   {' '.join(cmd[len(wmrsim_cmd):])}")
        print(f"{t['off']:8.3f} s  WMRSIM_JIT=0")
        print(f"{t['auto'] / t['off']:8.2f}    ratio (goal <= 1.2)")
        out["jit"] = {**t, "ratio": t["auto"] / t["off"], "overrides": args.set}
    if args.break_even:
        rows = []
        for duration in (float(x) for x in args.break_even.split(",")):
            cmd = [*wmrsim_cmd, "run", args.scenario, "--json", "--set", f"duration={duration:g}",
                   *(x for kv in args.set for x in ("--set", kv))]
            t = _paired(cmd, {"on": {**base, "WMRSIM_JIT": "1"}, "off": {**base, "WMRSIM_JIT": "0"}}, args.repeat)
            rows.append({"duration": duration, **t, "saved": t["off"] - t["on"]})
            print(f"duration {duration:6g} s: kernel {t['on']:6.3f} s, Python path {t['off']:6.3f} s, "
                  f"saved {t['off'] - t['on']:+.3f} s")
        out["break_even"] = rows
    print(f"median of {args.repeat}, paired; load average {os.getloadavg()[0]:.2f}")
    if args.output:
        args.output.write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
