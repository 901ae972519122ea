"""Issue 28: output paths are checked before anything runs, a bundled scenario name is not hidden
by a local file or folder of that name, and a run holds its --output folder (a second is refused)."""

from __future__ import annotations

import datetime
import json
import os
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from wmrsim.cli import main
from wmrsim.recorded import LOCK_FILE

SHORT = ["--set", "duration=0.1", "--set", "start=[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]", "--set", "score={}"]
LINUX_PROC = pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")


def _no_simulation(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every entry point that simulates fails the test if it is reached."""
    import wmrsim
    from wmrsim import bench, convergence, identify, leaderboard, sweep

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("it simulated before the bad output path was refused")

    for module, name in ((wmrsim, "run"), (bench, "bench"), (bench, "update_baseline"), (convergence, "converge"),
                         (leaderboard, "plan"), (leaderboard, "run"), (sweep, "make_sweep"), (sweep, "load_sweep"),
                         (sweep, "run_sweep"), (identify, "identify")):
        monkeypatch.setattr(module, name, refuse)


# ----- 1. output paths ------------------------------------------------------------------------------
@LINUX_PROC
@pytest.mark.parametrize("option, value, why", [
    ("--video", "/proc/nope/x.mp4", "the folder /proc/nope cannot be made (No such file or directory)"),
    ("--output", "/proc/nope", "the folder /proc/nope cannot be made (No such file or directory)"),
    ("--plots", "/proc/nope", "the folder /proc/nope cannot be made (No such file or directory)"),
    # folders that exist but take no new file (root included): before, these failed after the run
    ("--video", "/proc/x.mp4", "no file can be written in the folder /proc"),
    ("--plots", "/proc/self", "no file can be written in the folder /proc/self"),
    ("--output", "/proc/self", "no file can be written in the folder /proc/self"),
])
def test_run_refuses_an_output_path_it_cannot_write_before_the_run(option, value, why, monkeypatch, capsys):
    _no_simulation(monkeypatch)
    assert main(["run", "parking", option, value]) == 2
    out, err = capsys.readouterr()
    assert f"wmrsim: error: {option} {value}: {why}" in err
    assert "Traceback" not in err and out == ""


@LINUX_PROC
@pytest.mark.parametrize("argv, option, value", [
    (["bench", "parking", "--markdown", "/proc/x.md"], "--markdown", "/proc/x.md"),
    (["bench", "parking", "--report", "/proc/nope"], "--report", "/proc/nope"),
    (["bench", "parking", "--baseline", "/proc/b.json", "--update-baseline"], "--baseline", "/proc/b.json"),
    (["converge", "parking", "--output", "/proc/c.json"], "--output", "/proc/c.json"),
    (["leaderboard", "parking", "--output", "/proc/l.json"], "--output", "/proc/l.json"),
    (["leaderboard", "parking", "--html", "/proc/nope"], "--html", "/proc/nope"),
    (["leaderboard", "--markdown", "--readme", "/proc/R.md"], "--readme", "/proc/R.md"),
    (["sweep", "--scenario", "parking", "--axis", "duration=[0.1, 0.2]", "-o", "/proc/s.jsonl"], "--output",
     "/proc/s.jsonl"),
    (["identify", "diffdrive", "-o", "/proc/i.yaml"], "--output", "/proc/i.yaml"),
])
def test_every_command_refuses_an_output_path_it_cannot_write_before_running(argv, option, value, monkeypatch,
                                                                              capsys):
    _no_simulation(monkeypatch)
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert f"wmrsim: error: {option} {value}: " in err and ("cannot be made" in err or "no file can be written" in err)
    assert "Traceback" not in err and out == ""


def test_the_write_probe_leaves_nothing_behind_and_tells_files_from_folders(tmp_path):
    from wmrsim.io import output_problem

    (tmp_path / "keep.txt").write_text("mine\n")
    assert output_problem(tmp_path / "a" / "b" / "c.mp4", folder=False) is None
    assert output_problem(tmp_path / "a" / "b", folder=True) is None
    assert output_problem(tmp_path, folder=True) is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.txt"]  # no probe file, no folder made
    assert output_problem(tmp_path, folder=False) == "is a folder; expected a file name"
    assert output_problem(tmp_path / "keep.txt", folder=True).startswith("exists and is not a folder")
    assert output_problem(tmp_path / "keep.txt" / "x.md", folder=False) == \
        f"{tmp_path / 'keep.txt'} is a file, so the folder cannot be made"


# ----- 2. a bundled name against a local file or folder of that name ------------------------------
def test_a_bundled_name_wins_over_a_local_file_with_a_note_and_a_path_gets_the_file(tmp_path, monkeypatch, capsys):
    from wmrsim.scenario import resolve_path, scenario_dir

    monkeypatch.chdir(tmp_path)
    bundled = (scenario_dir() / "parking.yaml").read_text()
    Path("parking.yaml").write_text(bundled.replace("name: parking", "name: my_parking", 1))
    Path("parking").write_text("not: [a scenario\n")
    assert resolve_path("parking") == scenario_dir() / "parking.yaml"

    assert main(["validate", "parking"]) == 0
    out, err = capsys.readouterr()
    assert "ok (parking, " in out
    assert err.count("wmrsim: note:") == 1 and len(err.strip().splitlines()) == 1
    assert "parking: took the bundled scenario 'parking'; for the file here, give ./parking or ./parking.yaml" in err

    assert main(["validate", "./parking.yaml"]) == 0  # a path: the local file, and no note
    out, err = capsys.readouterr()
    assert "ok (my_parking, " in out and err == ""
    assert main(["validate", "parking.yaml"]) == 0  # ends in .yaml: a path too
    assert "ok (my_parking, " in capsys.readouterr().out
    assert main(["validate", "./parking"]) == 2  # the local file, which is not a scenario
    err = capsys.readouterr().err
    assert "parking: invalid YAML" in err and "Traceback" not in err


def test_a_run_folder_named_like_the_scenario_does_not_break_the_next_run_or_the_bench(tmp_path, monkeypatch,
                                                                                       capsys):
    """`wmrsim run parking --output parking`, then `wmrsim run parking` and a bare `wmrsim bench`
    (its default suite) in the same folder: the bundled scenarios are read, and a folder gets no note."""
    from wmrsim.bench import suite
    from wmrsim.scenario import bundled_scenarios, scenario_dir

    monkeypatch.chdir(tmp_path)
    assert main(["run", "parking", *SHORT, "--output", "parking"]) == 0
    assert (tmp_path / "parking" / "result.json").is_file()
    capsys.readouterr()
    assert main(["run", "parking", *SHORT]) == 0
    out, err = capsys.readouterr()
    assert "PASSED" in out and err == ""
    for i, name in enumerate(bundled_scenarios()):  # every bundled name shadowed by a local folder or file
        if name != "parking":
            (tmp_path / name).mkdir() if i % 2 else (tmp_path / name).write_text("x: [\n")
    scenarios = suite()
    assert scenarios and all(Path(s.source).parent == scenario_dir() for s in scenarios)


def test_other_bare_names_still_read_a_local_file_and_a_missing_yaml_names_the_bundled_one(tmp_path, monkeypatch,
                                                                                           capsys):
    from wmrsim.scenario import scenario_dir

    monkeypatch.chdir(tmp_path)
    text = (scenario_dir() / "parking.yaml").read_text().replace("name: parking", "name: mine", 1)
    Path("my_case").write_text(text)  # no bundled scenario is called my_case
    assert main(["validate", "my_case"]) == 0
    out, err = capsys.readouterr()
    assert "my_case: ok (mine, " in out and err == ""
    assert main(["validate", "parking.yml"]) == 2
    assert "parking.yml: file not found; the bundled scenario of that name is 'parking' (give it without .yml)" \
        in capsys.readouterr().err


# ----- 3. a run holds its --output folder ------------------------------------------------------------
_HOLDER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    import wmrsim
    from wmrsim.cli import main

    real_run, go = wmrsim.run, Path(sys.argv[1])

    def run_when_told(scenario, **options):
        while not go.exists():  # hold the lock until the test has tried its second run
            time.sleep(0.05)
        return real_run(scenario, **options)

    wmrsim.run = run_when_told
    sys.exit(main(sys.argv[2:]))
""")


def _wait_for(path: Path, process: subprocess.Popen, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        if process.poll() is not None:
            pytest.fail(f"the first run ended early: {process.communicate()}")
        if time.monotonic() > deadline:
            process.kill()
            pytest.fail(f"no {path} after {timeout} s")
        time.sleep(0.05)


def test_a_second_run_into_a_held_folder_is_refused_naming_the_holder(tmp_path, capsys):
    folder, go = tmp_path / "run", tmp_path / "go"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    first = subprocess.Popen([sys.executable, "-c", _HOLDER, str(go), "run", "parking", *SHORT, "--output",
                              str(folder)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        lock = folder / LOCK_FILE
        _wait_for(lock, first)
        holder = json.loads(lock.read_text())
        assert holder["pid"] == first.pid and holder["host"] == socket.gethostname()
        datetime.datetime.fromisoformat(holder["started"])

        assert main(["run", "open_loop_exercise", "--set", "duration=0.1", "--output", str(folder)]) == 2
        out, err = capsys.readouterr()
        assert (f"--output {folder}: another wmrsim run is writing to this folder now (pid {first.pid} on "
                f"{holder['host']}, started {holder['started']})") in err
        assert "Traceback" not in err and out == ""
        assert sorted(p.name for p in folder.iterdir()) == [LOCK_FILE]  # nothing of the second run
    finally:
        go.touch()
        out, err = first.communicate(timeout=120)
    assert first.returncode == 0, err
    assert not (folder / LOCK_FILE).exists()  # removed at the end
    result = json.loads((folder / "result.json").read_text())
    assert result["scenario"] == "parking" and len(result["cases"]) == 2
    assert sorted(p.name for p in folder.glob("case_*.csv")) == ["case_0.csv", "case_1.csv"]


def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_a_lock_left_by_a_dead_run_on_this_host_is_taken_over_with_a_note(tmp_path, capsys):
    folder = tmp_path / "run"
    folder.mkdir()
    pid = _dead_pid()
    stale = {"pid": pid, "host": socket.gethostname(), "started": "2026-01-01T00:00:00+00:00"}
    (folder / LOCK_FILE).write_text(json.dumps(stale))
    assert main(["run", "parking", *SHORT, "--output", str(folder)]) == 0
    err = capsys.readouterr().err
    assert f"wmrsim: note: --output {folder}: took over the lock of a run that ended without removing it (pid " \
           f"{pid} on {stale['host']}, started 2026-01-01T00:00:00+00:00): that process is gone" in err
    assert (folder / "result.json").is_file() and not (folder / LOCK_FILE).exists()


@pytest.mark.parametrize("host", ["this", "another-host.example"])
def test_a_lock_whose_holder_may_be_alive_is_never_taken_over(host, tmp_path, monkeypatch, capsys):
    """A live pid on this host, or any pid on another host (which cannot be asked): refused, exit 2."""
    import wmrsim

    monkeypatch.setattr(wmrsim, "run", lambda scenario, **options: pytest.fail("the second run ran"))
    folder = tmp_path / "run"
    folder.mkdir()
    holder = {"pid": os.getpid(), "host": socket.gethostname() if host == "this" else host,
              "started": "2026-01-01T12:00:00+01:00"}
    (folder / LOCK_FILE).write_text(json.dumps(holder))
    assert main(["run", "parking", *SHORT, "--output", str(folder)]) == 2
    err = capsys.readouterr().err
    assert f"(pid {os.getpid()} on {holder['host']}, started 2026-01-01T12:00:00+01:00)" in err
    assert f"if no run is writing there, remove {folder / LOCK_FILE}" in err and "Traceback" not in err
    assert json.loads((folder / LOCK_FILE).read_text()) == holder  # left as it was


def test_the_lock_is_removed_when_the_run_fails_or_is_interrupted(tmp_path, monkeypatch):
    import wmrsim

    folder = tmp_path / "run"

    def crash(scenario, **options):
        assert json.loads((folder / LOCK_FILE).read_text())["pid"] == os.getpid()  # held during the run
        raise RuntimeError("a bug in the run")

    monkeypatch.setattr(wmrsim, "run", crash)
    with pytest.raises(RuntimeError, match="a bug in the run"):
        main(["run", "parking", *SHORT, "--output", str(folder)])
    assert not (folder / LOCK_FILE).exists()

    def interrupted(scenario, **options):
        raise KeyboardInterrupt

    monkeypatch.setattr(wmrsim, "run", interrupted)
    assert main(["run", "parking", *SHORT, "--output", str(folder)]) == 130
    assert not (folder / LOCK_FILE).exists()
    monkeypatch.undo()
    assert main(["run", "parking", *SHORT, "--output", str(folder)]) == 0  # and the folder is free again
