"""Ctrl-C stops `run`, `bench`, `sweep` and `leaderboard` at once: exit 130 within 2 s, no
traceback, a partial summary of what finished, and no row a sweep did not finish (a worker killed
by the interrupt is not a crash).

The interrupt is sent as a terminal sends it: SIGINT to the command's whole process group, so the
pool's workers receive it too.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
#: how long a command may take to exit after Ctrl-C [s] (measured here: 0.1-0.2 s)
BOUND = 2.0


def _interrupt(args: list[str], tmp_path: Path, *, after: float) -> tuple[int, float, str]:
    """Start ``wmrsim ARGS``, send SIGINT to its process group ``after`` seconds later; (exit code,
    seconds from the signal to the exit, stderr)."""
    env = {**os.environ, "MUJOCO_GL": "egl", "PYTHONUNBUFFERED": "1"}
    process = subprocess.Popen([sys.executable, "-m", "wmrsim.cli", *args], cwd=tmp_path, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    time.sleep(after)
    assert process.poll() is None, "the command ended before the interrupt: give it more work"
    os.killpg(process.pid, signal.SIGINT)
    sent = time.perf_counter()
    try:
        _, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    return process.returncode, time.perf_counter() - sent, err


@pytest.mark.parametrize("args, summary", [
    (["run", "goalkeeper_shots"], r"goalkeeper_shots: interrupted after \d+ of 16 case\(s\)"),
    (["bench", "--quick", "--workers", "2"], r"bench: interrupted after \d+ of \d+ scenario\(s\) finished \(\d+ failed\)"),
    (["leaderboard", "--workers", "2", "circle_tracking", "line_tracking"], r"leaderboard: interrupted after \d+ of \d+"),
], ids=["run", "bench", "leaderboard"])
def test_ctrl_c_exits_130_at_once_with_a_partial_summary(args, summary, tmp_path):
    code, took, err = _interrupt(args, tmp_path, after=6.0)
    assert code == 130, err
    assert took < BOUND, f"{took:.2f} s to stop"
    assert "Traceback" not in err and "wmrsim: interrupted" in err
    assert re.search(summary, err), err


def test_ctrl_c_on_a_sweep_keeps_only_finished_rows(tmp_path):
    out = tmp_path / "rows.jsonl"
    spec = ROOT / "sweeps" / "goalkeeper_speed.yaml"
    code, took, err = _interrupt(["sweep", str(spec), "--output", str(out), "--workers", "2"], tmp_path, after=10.0)
    assert code == 130, err
    assert took < BOUND, f"{took:.2f} s to stop"
    assert "Traceback" not in err and re.search(r"sweep: interrupted after \d+ of 128 case\(s\)", err), err
    rows = [json.loads(line) for line in out.read_text().splitlines()] if out.exists() else []
    assert all(row["status"] != "crashed" for row in rows), [row.get("error") for row in rows]
    assert out.read_text().endswith("\n") if rows else True  # no half-written last line
