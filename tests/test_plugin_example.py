"""The plugin how-to, followed literally: pip-install examples/wmrsim-plugin-example and run its
controller by name from a scenario through the CLI.

The package is installed with pip into a temporary ``--target`` folder put on PYTHONPATH for the
CLI subprocess (offline: ``--no-index --no-build-isolation`` with the test venv's setuptools), so
the test venv itself is left unchanged.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).parents[1] / "examples" / "wmrsim-plugin-example"


def _can_build_wheels() -> bool:
    """pip --no-build-isolation needs setuptools >= 70.1 (bdist_wheel built in) or the wheel package."""
    try:
        import setuptools
        from packaging.version import Version
    except ImportError:
        return False
    try:
        import wheel  # noqa: F401

        return True
    except ImportError:
        return Version(setuptools.__version__) >= Version("70.1")


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory) -> Path:
    if not _can_build_wheels():
        pytest.skip("building the example offline needs setuptools>=70.1 (pip install -e '.[test]')")
    target = tmp_path_factory.mktemp("plugin_site")
    source = tmp_path_factory.mktemp("plugin_src") / EXAMPLE.name  # setuptools writes build/ next to the source
    shutil.copytree(EXAMPLE, source, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-index", "--no-build-isolation",
                    "--target", str(target), str(source)], check=True, capture_output=True, text=True)
    return target


def _wmrsim(*args: str, plugin: Path | None) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    env.pop("PYTHONPATH", None)
    if plugin is not None:
        env["PYTHONPATH"] = str(plugin)
    return subprocess.run([sys.executable, "-m", "wmrsim.cli", *args], env=env, capture_output=True, text=True,
                          timeout=300)


def test_installed_plugin_controller_runs_by_name_from_a_scenario(plugin_path):
    scenario = str(EXAMPLE / "scenario.yaml")
    without = _wmrsim("validate", scenario, plugin=None)
    assert without.returncode == 2 and "unknown controller 'example_go_to_goal'" in without.stderr

    listed = _wmrsim("list", plugin=plugin_path)
    assert listed.returncode == 0 and "example_go_to_goal" in listed.stdout
    described = _wmrsim("describe", "example_go_to_goal", plugin=plugin_path)
    assert "k_v = 0.8  [1/s]  constraint: > 0" in described.stdout

    run = _wmrsim("run", scenario, "--json", plugin=plugin_path)
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert result["controller"] == "example_go_to_goal" and result["passed"]
    (case,) = result["cases"]
    # it drove the 1.12 m to the goal on the MuJoCo plant and stopped within its 5 mm tolerance (+ coasting)
    assert case["metrics"]["final_position_error"] < 0.02
    assert case["metrics"]["path_length"] > 1.0

    bad = _wmrsim("run", scenario, "--set", "controller.k_v=-1", plugin=plugin_path)
    assert bad.returncode == 2 and "controller.k_v" in bad.stderr and "Traceback" not in bad.stderr
