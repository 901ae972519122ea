"""A run written to disk by ``wmrsim run --output DIR``, and read back for render, plot and report.

Layout of DIR (README "Output directory"):

- ``result.json``: the result JSON of DESIGN.md;
- ``case_<i>.csv``: one trajectory table per case;
- ``scenario.yaml``: the scenario as it ran (file plus ``--set`` overrides), so the world can be rebuilt;
- ``case_<i>.npz``: the whole recorded trajectory of case i, ``qpos`` included (``Trajectory.write_npz``).

Later commands add plots (``xy.png``, ...), videos (``case_<i>.mp4``) and ``report.html``. Every
file is written atomically (``wmrsim.io``), and ``result.json`` last, so a folder with a
``result.json`` holds a whole run. A folder that holds a run is not written into again unless
asked (:func:`check_output_dir`, ``--overwrite``), and then only wmrsim's own files are removed.
While a run writes there it holds ``.wmrsim.lock`` (:func:`output_lock`), so two runs never mix.
"""

from __future__ import annotations

import contextlib
import datetime
import json
import math
import os
import re
import socket
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from wmrsim.io import atomic_path, atomic_write_text, output_problem
from wmrsim.kinematics import Pose
from wmrsim.scenario import Scenario, ScenarioError, dump_yaml, load_yaml, read_text, validate
from wmrsim.trajectory import Trajectory

SCENARIO_FILE = "scenario.yaml"
RESULT_FILE = "result.json"


#: the files of a run folder that wmrsim writes (the only ones ``--overwrite`` removes)
_RUN_FILE = re.compile(r"^(result\.json|scenario\.yaml|report\.html|xy\.png|errors\.png|velocities\.png"
                       r"|torques\.png|case_\d+\.(csv|npz|mp4|gif))$")


class OutputError(Exception):
    """An output path that cannot be written, or one that would mix two runs (exit 2)."""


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


def json_safe(value: Any) -> Any:
    """A copy of plain JSON data with every NaN or infinity replaced by None (``null``)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def result_json(result: Any) -> str:
    """The result JSON text of a Result: strict JSON (no NaN: a missing value is ``null``)."""
    return json.dumps(json_safe(result.to_dict()), indent=2, allow_nan=False) + "\n"


def run_files(directory: Path) -> list[Path]:
    """The files of ``directory`` that a wmrsim run wrote (result, scenario, cases, plots, videos, report)."""
    if not directory.is_dir():
        return []
    return sorted(p for p in directory.iterdir() if _RUN_FILE.match(p.name) and p.is_file())


#: the lock file of a run folder, while a run writes there (:func:`output_lock`)
LOCK_FILE = ".wmrsim.lock"


def _holder(path: Path) -> dict[str, Any] | None:
    """The run named by the lock file ``path`` (``pid``, ``host``, ``started``), or None when it
    cannot be read or names none (e.g. a run stopped between making it and writing it)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("pid"), int) or not isinstance(data.get("host"), str):
        return None
    return data


def _holder_text(holder: dict[str, Any] | None) -> str:
    if holder is None:
        return ""
    return f" (pid {holder['pid']} on {holder['host']}, started {holder.get('started', '?')})"


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host (``kill(pid, 0)``: a probe, no signal sent)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):  # exists but is another user's (or cannot be asked: assume alive)
        return True
    return True


def _stderr_note(text: str) -> None:
    print(f"wmrsim: note: {text}", file=sys.stderr)


def _create_lock(path: Path, record: dict[str, Any]) -> bool:
    """Make the lock file atomically (``O_CREAT | O_EXCL``); False if it exists already."""
    try:
        handle = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
    except FileExistsError:
        return False
    with os.fdopen(handle, "w", encoding="utf-8") as f:
        f.write(json.dumps(record) + "\n")
    return True


@contextlib.contextmanager
def output_lock(directory: str | Path, *, option: str = "--output",
                note: Callable[[str], None] = _stderr_note) -> Iterator[None]:
    """Hold ``directory`` for one run, from before it starts until its last file is written: a second
    run into the same folder meanwhile is refused at once (:class:`OutputError`, exit 2, naming the
    holder) instead of mixing its files with this one's. The folder is made if missing.

    The lock is ``DIR/.wmrsim.lock``, made with ``O_CREAT | O_EXCL`` (one run wins, on any file
    system), holding the run's pid, host and start time, and removed when the block ends, on an error
    too. A lock left by a run that was killed (its pid gone on this host) is taken over, with a
    ``note``. Where ``fcntl`` exists, the run also holds an advisory ``flock`` on the folder, which
    the system drops however the process ends."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    lock = directory / LOCK_FILE

    def refuse(holder: dict[str, Any] | None) -> OutputError:
        return OutputError(f"{option} {directory}: another wmrsim run is writing to this folder now"
                           f"{_holder_text(holder)}; wait for it to finish, or give another folder (if no "
                           f"run is writing there, remove {lock})")

    handle = None
    try:
        import fcntl
    except ImportError:  # not POSIX: the lock file alone
        fcntl = None  # type: ignore[assignment]
    try:
        if fcntl is not None:
            handle = os.open(directory, os.O_RDONLY)
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise refuse(_holder(lock)) from None
        record = {"pid": os.getpid(), "host": socket.gethostname(),
                  "started": datetime.datetime.now().astimezone().isoformat(timespec="seconds")}
        if not _create_lock(lock, record):
            holder = _holder(lock)
            if holder is None or holder["host"] != record["host"] or _alive(holder["pid"]):
                raise refuse(holder)
            note(f"{option} {directory}: took over the lock of a run that ended without removing it"
                 f"{_holder_text(holder)}: that process is gone")
            with contextlib.suppress(FileNotFoundError):
                lock.unlink()
            if not _create_lock(lock, record):  # another run took it over first
                raise refuse(_holder(lock))
        try:
            yield
        finally:
            if _holder(lock) == record:  # still ours (not removed and re-made by someone else)
                with contextlib.suppress(OSError):
                    lock.unlink()
    finally:
        if handle is not None:
            os.close(handle)


def check_output_dir(directory: str | Path, *, overwrite: bool = False, option: str = "--output") -> None:
    """Refuse, before a run, an output folder that cannot be written or holds another run.

    ``overwrite`` accepts a folder that holds a run (:func:`clear_run` removes its files when the
    new run is written).
    """
    directory = Path(directory)
    problem = output_problem(directory, folder=True)
    if problem is not None:
        raise OutputError(f"{option} {directory}: {problem}")
    found = run_files(directory)
    if found and not overwrite:
        names = ", ".join(p.name for p in found[:4]) + (f" and {len(found) - 4} more" if len(found) > 4 else "")
        raise OutputError(f"{option} {directory}: the folder holds another run ({names}); pass --overwrite to "
                          "replace it (only wmrsim's files are removed), or choose another folder")


def clear_run(directory: Path) -> list[Path]:
    """Remove the files of a previous run from ``directory`` (only those :func:`run_files` names)."""
    found = run_files(directory)
    for path in found:
        path.unlink()
    return found


def write_replay(scenario: Scenario, result: Any, directory: Path) -> None:
    """``scenario.yaml`` and ``case_<i>.npz`` beside the result, enough to replay every case."""
    directory.mkdir(parents=True, exist_ok=True)
    for i, case in enumerate(result.cases):
        if case.trajectory is not None:
            with atomic_path(directory / case_file(i, ".npz")) as temp:
                case.trajectory.write_npz(temp)
    atomic_write_text(directory / SCENARIO_FILE, dump_yaml(_plain(scenario.raw), sort_keys=False))


def write_run(scenario: Scenario, result: Any, directory: Path) -> None:
    """``result.json`` and the replay files (no CSV): what :func:`read_run` needs."""
    directory.mkdir(parents=True, exist_ok=True)
    write_replay(scenario, result, directory)
    atomic_write_text(directory / RESULT_FILE, result_json(result))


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
        result = json.loads(read_text(result_path))
        cases = result["cases"]
        if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
            raise TypeError("'cases' is not a list of objects")
    except (json.JSONDecodeError, KeyError, TypeError, RecursionError) as exc:
        raise ScenarioError(str(result_path), [("", f"not a wmrsim result JSON ({exc})")]) from None
    scenario_path = _need(directory / SCENARIO_FILE)
    try:
        raw = load_yaml(read_text(scenario_path))
    except (yaml.YAMLError, RecursionError) as exc:
        raise ScenarioError(str(scenario_path), [("", f"invalid YAML: {exc}")]) from None
    if not isinstance(raw, dict):
        raise ScenarioError(str(scenario_path), [("", "expected a mapping of scenario keys")])
    # it already ran: gains outside the controller's conditions were forced then, and the world checked
    scenario = validate(raw, str(scenario_path), force=True, check_world=False)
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

