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
