"""Start-up stays lean: what ``wmrsim --help`` and ``wmrsim run parking --json`` import.

Each check runs in a fresh interpreter and reads ``sys.modules``: a module-level import of a heavy
package (matplotlib, imageio, ray, gymnasium, scipy...) or of a subsystem the command does not use
(rendering, plots, reports, sweeps, the leaderboard, the environment API, other tasks' code) fails
it. No timing is asserted; ``scripts/startup.py`` measures the times.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

#: third-party packages no plain run needs (plots, video, parallel runs, Gymnasium, identification)
HEAVY = ("matplotlib", "imageio", "imageio_ffmpeg", "PIL", "ray", "gymnasium", "shimmy", "scipy", "tqdm", "jinja2",
         "rich", "pandas", "IPython")
#: wmrsim modules a run of the parking scenario (pose task, polar controller) does not need
UNUSED = ("wmrsim.render", "wmrsim.plots", "wmrsim.report", "wmrsim.bench", "wmrsim.leaderboard", "wmrsim.sweep",
          "wmrsim.parallel", "wmrsim.identify", "wmrsim.env", "wmrsim.references", "wmrsim.field",
          "wmrsim.tasks.goalkeeper", "wmrsim.tasks.tracking", "wmrsim.tasks.path_following",
          "wmrsim.controllers.goalkeeper", "wmrsim.controllers.tracking", "wmrsim.controllers.open_loop")


def _modules_after(code: str) -> dict:
    """Run ``code`` in a fresh interpreter; the set of top-level packages and wmrsim modules it left in sys.modules."""
    probe = code + "\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))\n"
    # a plain install: the optional compiled kernel (extra jit; numba pulls in more) stays off
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "WMRSIM_JIT": "0"}
    proc = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    names = json.loads(proc.stdout.strip().splitlines()[-1])
    return {"top": {n.split(".")[0] for n in names}, "all": set(names)}


def test_importing_the_cli_loads_no_simulation_stack():
    """``wmrsim --help`` pays for argparse only: not mujoco, numpy, dm_control, pydantic or yaml."""
    loaded = _modules_after("import wmrsim.cli")
    assert not loaded["top"] & {"mujoco", "numpy", "dm_control", "pydantic", "yaml", *HEAVY}
    assert {m for m in loaded["all"] if m.startswith("wmrsim.")} <= {"wmrsim.cli", "wmrsim.cli_media"}


def test_the_package_api_resolves_on_first_use():
    loaded = _modules_after("import wmrsim\nassert callable(wmrsim.run) and wmrsim.Result.__name__ == 'Result'")
    assert "mujoco" in loaded["top"] and "wmrsim.runner" in loaded["all"]
    assert not loaded["top"] & set(HEAVY)


@pytest.mark.parametrize("stage", ["load", "run"])
def test_a_parking_run_imports_only_what_it_uses(stage):
    """Loading the parking scenario, and a short run of it through the CLI with --json, import
    neither the heavy optional packages, dm_control, nor the unused subsystems; the other tasks' and
    controllers' modules stay unloaded (registries import a module when a scenario names it)."""
    code = {
        "load": "from wmrsim.scenario import load_scenario\nload_scenario('parking')",
        "run": ("import contextlib, io\nfrom wmrsim.cli import main\n"
                "with contextlib.redirect_stdout(io.StringIO()) as out:\n"
                "    main(['run', 'parking', '--json', '--set', 'duration=0.02', '--set', 'start=[[1.8, 0.0, 0.0]]'])\n"
                "assert '\"scenario\": \"parking\"' in out.getvalue()"),
    }[stage]
    loaded = _modules_after(code)
    assert {"mujoco", "pydantic", "wmrsim.tasks.pose", "wmrsim.controllers.pose"} <= loaded["all"]
    assert not loaded["top"] & {*HEAVY, "dm_control", "absl", "lxml"}  # worlds are composed with mujoco.MjSpec
    assert not loaded["all"] & set(UNUSED)


def test_declared_registry_names_are_the_ones_their_modules_register():
    """Every lazily declared task and controller is registered by the module that declares it,
    and importing every module registers nothing undeclared."""
    code = (
        "from wmrsim.controllers import CONTROLLERS\nfrom wmrsim.tasks import TASKS\n"
        "declared = {r.kind: dict(r._lazy) for r in (CONTROLLERS, TASKS)}\n"
        "names = {r.kind: r.names() for r in (CONTROLLERS, TASKS)}\n"
        "for r in (CONTROLLERS, TASKS):\n"
        "    r.load_all()\n"
        "    assert r.names() == names[r.kind], (r.names(), names[r.kind])\n"
        "    for name, module in declared[r.kind].items():\n"
        "        assert r.get(name).__module__ == module, (name, module)\n"
        "    assert not r._lazy\n"
    )
    loaded = _modules_after(code)
    assert {"wmrsim.tasks.goalkeeper", "wmrsim.controllers.tracking"} <= loaded["all"]


def test_bundled_scenarios_read_the_same_with_the_fast_loader():
    """The bundled scenarios go through libyaml's parser (``wmrsim list`` reads all of them): every
    one reads to the same values and types as through the pure-Python :class:`YamlLoader`, and a
    1.2-style float such as ``1e-3`` is a float with both."""
    import yaml

    from wmrsim.resources import scenario_dir
    from wmrsim.scenario import _BundledLoader, bundled_scenarios, load_yaml, read_yaml

    assert bundled_scenarios()
    for name in bundled_scenarios():
        path = scenario_dir() / f"{name}.yaml"
        text = path.read_text(encoding="utf-8")
        assert repr(yaml.load(text, Loader=_BundledLoader)) == repr(load_yaml(text)), name  # noqa: S506
        assert repr(read_yaml(path)) == repr(load_yaml(text)), name
    assert yaml.load("a: 1e-3\nb: 2E6\nc: '1e6'", Loader=_BundledLoader) == {"a": 1e-3, "b": 2e6, "c": "1e6"}  # noqa: S506



def test_the_console_script_loads_with_the_collector_paused_and_runs_with_it_on():
    """``wmrsim run`` imports the simulation stack with the cyclic collector paused, then freezes it
    and runs with the collector back on (a long sweep must not grow without bound); it exits with
    main's code."""
    code = ("import gc, sys\nfrom wmrsim import cli\nseen = []\n"
            "class Probe:\n    def find_spec(self, name, path=None, target=None):\n"
            "        if name == 'wmrsim.runner':\n            seen.append(gc.isenabled())\n"
            "sys.meta_path.insert(0, Probe())\n"
            "sys.argv = ['wmrsim', 'run', 'parking', '--json', '--set', 'duration=0.02', '--set', 'start=[[1.8, 0.0, 0.0]]']\n"
            "try:\n    cli.console_main()\nexcept SystemExit as exc:\n"
            "    print(f'LOADING {seen} RUN {gc.isenabled()} FROZEN {gc.get_freeze_count() > 20_000} EXIT {exc.code}',"
            " file=sys.stderr)\n")
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "WMRSIM_JIT": "0"}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    # exit 1: a 0.02 s park fails its score
    assert "LOADING [False] RUN True FROZEN True EXIT 1" in proc.stderr, proc.stderr
