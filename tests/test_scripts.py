"""The scripts in scripts/ create the folders they write into (README: ``--out out/parking.png``)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import imageio.v3 as iio
import pytest

pytest.importorskip("matplotlib")

SCRIPTS = Path(__file__).parents[1] / "scripts"


def test_plot_parking_convergence_creates_its_output_folder(tmp_path):
    out = tmp_path / "not" / "there" / "parking.png"
    done = subprocess.run([sys.executable, str(SCRIPTS / "plot_parking_convergence.py"), "--out", str(out),
                           "--duration", "4", "--plant", "kinematic"],
                          env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")},
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    image = iio.imread(out)
    assert image.shape[:2] == (540, 960) and image[..., :3].std() > 10  # 8 x 4.5 in at 120 dpi, not blank


def test_compare_baselines_counts_identical_and_names_what_moved(tmp_path):
    import json

    base = Path(__file__).parents[1] / "benchmarks" / "baseline.json"
    data = json.loads(base.read_text())
    first = next(iter(data["scenarios"].values()))["cases"][0]
    metric = next(m for m, v in first["metrics"].items() if v)
    first["metrics"][metric] *= 1.01
    moved = tmp_path / "moved.json"
    moved.write_text(json.dumps(data))
    same = subprocess.run([sys.executable, str(SCRIPTS / "compare_baselines.py"), str(base), str(base)],
                          capture_output=True, text=True, timeout=60)
    assert same.returncode == 0 and " 0 beyond" in same.stdout and "0 within" in same.stdout
    diff = subprocess.run([sys.executable, str(SCRIPTS / "compare_baselines.py"), str(base), str(moved)],
                          capture_output=True, text=True, timeout=60)
    assert diff.returncode == 0 and "1 beyond" in diff.stdout and f"case 0 {metric}" in diff.stdout


def test_compare_baselines_writes_what_moved_as_json(tmp_path):
    import json

    base = Path(__file__).parents[1] / "benchmarks" / "baseline.json"
    data = json.loads(base.read_text())
    data["scenarios"]["parking"]["cases"][1]["metrics"]["path_length"] *= 1.5
    data["scenarios"]["parking"]["cases"][2]["passed"] = False
    moved, out = tmp_path / "moved.json", tmp_path / "diff.json"
    moved.write_text(json.dumps(data))
    done = subprocess.run([sys.executable, str(SCRIPTS / "compare_baselines.py"), str(base), str(moved),
                           "--json", str(out)], capture_output=True, text=True, timeout=60)
    assert done.returncode == 1  # a pass/fail change
    diff = json.loads(out.read_text())
    (entry,) = diff["beyond"]
    assert (entry["scenario"], entry["case"], entry["metric"]) == ("parking", 1, "path_length")
    assert entry["rel"] == pytest.approx(0.5) and entry["new"] == pytest.approx(1.5 * entry["old"])
    assert [(c["scenario"], c["case"]) for c in diff["status_changes"]] == [("parking", 2)]


def test_bench_chaos_finds_a_regular_scenario_regular(tmp_path):
    """Line tracking has no contacts to amplify a 1e-9 change of the start: nothing is chaotic, and every
    spread is far below the cross-version band."""
    import json

    out = tmp_path / "chaos.json"
    done = subprocess.run([sys.executable, str(SCRIPTS / "bench_chaos.py"), "line_tracking", "--set", "duration=12",
                           "--workers", "1", "--out", str(out)],
                          env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")},
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    data = json.loads(out.read_text())
    assert data["delta"] == 1e-9 and len(data["perturbations"]) == 3
    entries = {e["metric"]: e for e in data["entries"]}
    assert {"rms_cross_track_error", "kinematic_deviation", "effort"} <= set(entries)
    assert not any(e["chaotic"] for e in entries.values())
    # a 1e-9 m change of the start moves the cross-track error by about 1e-9 m, no more
    assert 0 < entries["rms_cross_track_error"]["max_abs"] < 1e-8
