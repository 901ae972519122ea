"""A run written to disk by ``wmrsim run --output DIR``, and read back for render, plot and report.

Layout of DIR (README "Output directory"):

- ``result.json``: the result JSON of DESIGN.md;
- ``case_<i>.csv``: one trajectory table per case;
- ``scenario.yaml``: the scenario as it ran (file plus ``--set`` overrides), so the world can be rebuilt;
- ``case_<i>.npz``: the whole recorded trajectory of case i, ``qpos`` included (``Trajectory.write_npz``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from wmrsim.kinematics import Pose
from wmrsim.scenario import Scenario, ScenarioError, validate
from wmrsim.trajectory import Trajectory

SCENARIO_FILE = "scenario.yaml"
RESULT_FILE = "result.json"


def case_file(i: int, suffix: str) -> str:
    """``case_<i><suffix>``, e.g. ``case_0.npz``, ``case_0.mp4``."""
    return f"case_{i}{suffix}"


def _plain(value: Any) -> Any:
    """YAML-safe copy: tuples (poses) become lists, numpy scalars plain numbers."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "item") and callable(value.item):
        return value.item()
    return value


def write_replay(scenario: Scenario, result: Any, directory: Path) -> None:
    """``scenario.yaml`` and ``case_<i>.npz`` beside the result, enough to replay every case."""
    directory.mkdir(parents=True, exist_ok=True)
    (directory / SCENARIO_FILE).write_text(yaml.safe_dump(_plain(scenario.raw), sort_keys=False))
    for i, case in enumerate(result.cases):
        if case.trajectory is not None:
            case.trajectory.write_npz(directory / case_file(i, ".npz"))


def write_run(scenario: Scenario, result: Any, directory: Path) -> None:
    """``result.json`` and the replay files (no CSV): what :func:`read_run` needs."""
    directory.mkdir(parents=True, exist_ok=True)
    (directory / RESULT_FILE).write_text(json.dumps(result.to_dict(), indent=2) + "\n")
    write_replay(scenario, result, directory)


@dataclass
class RecordedRun:
    """A run read back from DIR: the result JSON, the scenario and one trajectory per case."""

    directory: Path
    result: dict[str, Any]
    scenario: Scenario
    trajectories: list[Trajectory | None]

    @property
    def starts(self) -> list[Pose]:
        return [Pose(*case["start"]) for case in self.result["cases"]]


def _need(path: Path) -> Path:
    if not path.is_file():
        raise ScenarioError(str(path), [("", "file not found; expected a directory written by "
                                         "`wmrsim run SCENARIO --output DIR`")])
    return path


def read_run(directory: str | Path) -> RecordedRun:
    """Read DIR back. Raises :class:`ScenarioError` (exit 2) naming the file that is missing or bad."""
    directory = Path(directory)
    if not directory.is_dir():
        raise ScenarioError(str(directory), [("", "not a directory; expected the DIR of `wmrsim run --output DIR`")])
    result_path = _need(directory / RESULT_FILE)
    try:
        result = json.loads(result_path.read_text())
        cases = result["cases"]
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise ScenarioError(str(result_path), [("", f"not a wmrsim result JSON ({exc})")]) from None
    scenario_path = _need(directory / SCENARIO_FILE)
    raw = yaml.safe_load(scenario_path.read_text())
    if not isinstance(raw, dict):
        raise ScenarioError(str(scenario_path), [("", "expected a mapping of scenario keys")])
    # it already ran, so gains outside the controller's conditions were forced then
    scenario = validate(raw, str(scenario_path), force=True)
    trajectories: list[Trajectory | None] = []
    for i in range(len(cases)):
        path = directory / case_file(i, ".npz")
        if not path.is_file():
            trajectories.append(None)
            continue
        try:
            trajectories.append(Trajectory.read_npz(path))
        except (KeyError, ValueError, OSError) as exc:
            raise ScenarioError(str(path), [("", f"not a wmrsim trajectory file ({exc})")]) from None
    if all(t is None for t in trajectories):
        _need(directory / case_file(0, ".npz"))
    return RecordedRun(directory, result, scenario, trajectories)

