"""Output paths are checked before the run, runs are never mixed, files are written atomically,
and a broken plugin does not break wmrsim."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from wmrsim.cli import main
from wmrsim.io import atomic_path, atomic_write_text

SHORT = ["--set", "duration=0.1", "--set", "start=[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]"]


def _strict(text: str):
    def refuse(name):
        raise AssertionError(f"{name} in strict JSON")

    return json.loads(text, parse_constant=refuse)


def test_output_naming_a_file_is_refused_before_the_run(tmp_path, capsys):
    target = tmp_path / "taken"
    target.write_text("a user's file\n")
    assert main(["run", "parking", *SHORT, "--output", str(target)]) == 2
    out, err = capsys.readouterr()
    assert f"--output {target}: exists and is not a folder" in err and "Traceback" not in err
    assert out == ""  # no table: nothing ran
    assert target.read_text() == "a user's file\n"
    assert main(["run", "parking", *SHORT, "--output", str(target / "below")]) == 2
    assert "is a file, so the folder cannot be made" in capsys.readouterr().err


def test_a_folder_holding_another_run_is_refused_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "parking", *SHORT, "--set", "score={}", "--output", str(out)]) == 0
    (out / "notes.txt").write_text("mine\n")  # a user's file in the folder
    (out / "xy.png").write_bytes(b"old plot")  # a plot of the old run
    capsys.readouterr()
    argv = ["run", "open_loop_exercise", "--set", "duration=0.1", "--output", str(out)]
    assert main(argv) == 2
    out_text, err = capsys.readouterr()
    assert "holds another run (case_0.csv" in err and "--overwrite" in err and out_text == ""
    assert _strict((out / "result.json").read_text())["scenario"] == "parking"  # untouched

    assert main([*argv, "--overwrite"]) in (0, 1)
    result = _strict((out / "result.json").read_text())
    assert result["scenario"] == "open_loop_exercise" and len(result["cases"]) == 1
    assert sorted(p.name for p in out.iterdir()) == ["case_0.csv", "case_0.npz", "notes.txt", "result.json",
                                                    "scenario.yaml"]  # parking's case_1 and plot are gone
    assert (out / "notes.txt").read_text() == "mine\n"


def test_result_files_are_complete_strict_json_and_readable_by_others(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "parking", *SHORT, "--set", "score={}", "--output", str(out)]) == 0
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary file left behind
    _strict((out / "result.json").read_text())
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE((out / "result.json").stat().st_mode) == 0o666 & ~umask


def test_atomic_write_keeps_the_old_file_when_the_write_fails(tmp_path):
    path = tmp_path / "result.json"
    atomic_write_text(path, "old\n")
    with pytest.raises(RuntimeError):
        with atomic_path(path) as temp:
            temp.write_text("half of the new")
            raise RuntimeError("killed while writing")
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["result.json"]
    with atomic_path(path) as temp:
        assert temp.parent == tmp_path and temp.suffix == ".json"  # same folder, so os.replace is atomic
        temp.write_text("new\n")
    assert path.read_text() == "new\n"


def test_plots_path_that_is_a_file_is_refused_before_the_run(tmp_path, capsys):
    taken = tmp_path / "plots"
    taken.write_text("x")
    assert main(["run", "parking", *SHORT, "--plots", str(taken)]) == 2
    out, err = capsys.readouterr()
    assert f"--plots {taken}: exists and is not a folder" in err and out == ""


def _broken_plugin(site: Path) -> None:
    """A distribution on ``site`` whose controller entry point raises when imported."""
    dist = site / "broken_wmrsim_plugin-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-wmrsim-plugin\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[wmrsim.controllers]\nbroken = broken_wmrsim_plugin\n")
    (site / "broken_wmrsim_plugin.py").write_text("raise ImportError('this plugin needs torch')\n")


@pytest.mark.parametrize("argv", [["list"], ["validate", "parking"]])
def test_a_plugin_that_fails_to_import_warns_once_and_builtins_work(argv, tmp_path):
    _broken_plugin(tmp_path)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run([sys.executable, "-m", "wmrsim.cli", *argv], capture_output=True, text=True, env=env,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    warnings = [line for line in proc.stderr.splitlines() if "warning" in line]
    assert warnings == [textwrap.dedent("""\
        wmrsim: warning: skipped the controller plugin 'broken' = 'broken_wmrsim_plugin' (package \
broken-wmrsim-plugin 0.1) of entry-point group 'wmrsim.controllers': importing it raised ImportError: \
this plugin needs torch""")]
    assert ("polar_pose" in proc.stdout) if argv == ["list"] else ("ok" in proc.stdout)


def test_a_nan_metric_is_null_in_json_output_and_result_file(tmp_path, capsys, monkeypatch):
    import wmrsim

    real_run = wmrsim.run

    def run_with_a_nan_metric(scenario, **options):
        result = real_run(scenario, **options)
        result.metrics["path_length"] = float("nan")
        result.cases[0].metrics["effort"] = float("inf")
        return result

    monkeypatch.setattr(wmrsim, "run", run_with_a_nan_metric)
    out = tmp_path / "run"
    assert main(["run", "parking", *SHORT, "--set", "score={}", "--json", "--output", str(out)]) == 0
    for text in (capsys.readouterr().out, (out / "result.json").read_text()):
        data = _strict(text)
        assert data["metrics"]["path_length"] is None and data["cases"][0]["metrics"]["effort"] is None


@pytest.mark.parametrize("option, value", [("--output", "/proc/nope"), ("--plots", "/proc/nope"),
                                           ("--video", "/proc/nope/x.mp4")])
def test_a_folder_the_system_will_not_make_is_refused_before_the_run(option, value, monkeypatch, capsys):
    """/proc refuses new folders: exit 2 naming the option and the system's reason, with no run and no traceback."""
    import wmrsim
    from wmrsim.cli import main

    def refuse(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        raise AssertionError("the scenario ran before the bad path was refused")

    monkeypatch.setattr(wmrsim, "run", refuse)
    assert main(["run", "parking", option, value]) == 2
    err = capsys.readouterr().err
    assert f"{option} {value}:" in err and "cannot be made (No such file or directory)" in err
    assert "Traceback" not in err


def test_the_folder_probe_leaves_nothing_behind(tmp_path):
    from wmrsim.io import folder_problem

    target = tmp_path / "a" / "b" / "c"
    assert folder_problem(target) is None and not (tmp_path / "a").exists()
    (tmp_path / "file").write_text("x")
    assert folder_problem(tmp_path / "file" / "sub") is not None


def test_two_runs_into_one_output_folder_never_mix(tmp_path, capsys, monkeypatch):
    """While a run holds --output DIR (its lock, from before the run until its files are written), a
    second run into DIR exits 2 at once, before running, and the first run's files are its own."""
    import fcntl

    import wmrsim

    folder = tmp_path / "run"
    folder.mkdir()
    handle = os.open(folder, os.O_RDONLY)
    fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as the first run holds it
    try:
        monkeypatch.setattr(wmrsim, "run", lambda scenario, **options: pytest.fail("the second run ran"))
        assert main(["run", "parking", *SHORT, "--output", str(folder)]) == 2
        err = capsys.readouterr().err
        assert f"--output {folder}: another wmrsim run is writing to this folder now" in err and "Traceback" not in err
        assert list(folder.iterdir()) == []
    finally:
        os.close(handle)
    monkeypatch.undo()
    assert main(["run", "parking", *SHORT, "--output", str(folder)]) == 1  # the lock is free: it runs (and fails its score in 0.1 s)
    assert (folder / "result.json").exists()


def _interrupt(command: list[str], *, after: float) -> subprocess.CompletedProcess:
    """Run ``command`` and send it SIGINT (Ctrl-C) after ``after`` seconds, with SIGINT's default
    disposition (a background shell, such as CI's, would have the child ignore it)."""
    import signal
    import time

    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(after)
    process.send_signal(signal.SIGINT)
    began = time.monotonic()
    out, err = process.communicate(timeout=60)
    return subprocess.CompletedProcess(command, process.returncode, out, err + f"\n[stopped in {time.monotonic() - began:.1f} s]")


def test_ctrl_c_stops_the_bench_at_once_without_a_traceback():
    """Measured: before, the pool ran every queued case first (37-76 s) and printed a traceback."""
    done = _interrupt([sys.executable, "-m", "wmrsim.cli", "bench", "--workers", "2"], after=6.0)
    assert done.returncode == 130, done.stderr
    assert "wmrsim: interrupted" in done.stderr and "Traceback" not in done.stderr
    seconds = float(done.stderr.rsplit("[stopped in ", 1)[1].split(" s]")[0])
    assert seconds < 10.0


def test_a_sweep_stopped_before_its_first_row_leaves_no_file(tmp_path, monkeypatch):
    from wmrsim import sweep

    spec = sweep.make_sweep("parking", axes={"controller.k_rho": [2.0, 3.0]}, overrides=["duration=0.2"])

    def interrupted(*args, **kwargs):  # Ctrl-C while the first cases run
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep, "_run_local", interrupted)
    out = tmp_path / "r.jsonl"
    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(spec, out, workers=1, progress=False)
    assert not out.exists()  # a 0-byte file would demand --resume next time
