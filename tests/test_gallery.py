"""scripts/gallery.py: its pictures are of bundled scenarios, docs/gallery.md shows them, its GIFs
decode to the frames it was given, and one tiny render writes a picture that is not blank."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

import wmrsim  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from wmrsim.scenario import bundled_scenarios, load_scenario

ROOT = Path(__file__).parents[1]
SCRIPT = ROOT / "scripts" / "gallery.py"


def _gallery():
    spec = importlib.util.spec_from_file_location("gallery_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


gallery = _gallery()


def test_every_picture_is_a_bundled_scenario_and_a_case_it_has():
    names = [entry.name for entry in gallery.ENTRIES]
    assert set(names) <= set(bundled_scenarios())
    # issue 28: parking, the car parking, a car lap, a goalkeeper save, the skid-steer turning
    assert {"parking", "car_parking", "goalkeeper_shots"} <= set(names)
    assert any(n.startswith("car_lap") for n in names) and any(n.startswith("skid_") for n in names)
    assert len({entry.stem for entry in gallery.ENTRIES}) == len(gallery.ENTRIES)  # no file written twice
    for entry in gallery.ENTRIES:
        scenario = load_scenario(entry.name, check_world=False)
        assert (entry.case is None) == (entry.pick is not None), entry.name
        if entry.case is not None:
            assert 0 <= entry.case < len(scenario.starts), entry.name


def test_the_docs_page_shows_each_picture_with_its_caption_and_command():
    page = (ROOT / "docs" / "gallery.md").read_text()
    for entry in gallery.ENTRIES:
        assert f"](images/gallery/{entry.stem}.gif)" in page, entry.stem
        assert entry.caption in page, entry.name
        if entry.case is not None:
            assert gallery.command(entry, entry.case) in page
    assert "python scripts/gallery.py" in page
    assert gallery.command(gallery.ENTRIES[0], 2) == "wmrsim run parking --case 2 --video out.mp4"
    assert gallery.command(gallery.ENTRIES[1], 0) == "wmrsim run car_parking --video out.mp4"


def _case(saved, path_length, ball_x, ball_y):
    trajectory = SimpleNamespace(extra={"ball_x": np.asarray(ball_x, float), "ball_y": np.asarray(ball_y, float)})
    return SimpleNamespace(metrics={"saved": saved, "path_length": path_length}, trajectory=trajectory)


def test_the_save_shown_is_a_saved_shot_with_the_longest_run_for_its_scene():
    result = SimpleNamespace(scenario="goalkeeper_shots", cases=[
        _case(0.0, 9.0, [0, 1], [0, 1]),      # a goal: never shown, however far the keeper ran
        _case(1.0, 2.0, [0, 8], [0, 1]),      # saved, 2 m of running on an 8 m scene: 0.25
        _case(1.0, 1.5, [0, 3], [0, 2]),      # saved, 1.5 m on a 3 m scene: 0.5
        _case(None, 5.0, [0, 1], [0, 1]),     # no verdict
    ])
    assert gallery.best_save(result) == 2
    result.cases[2].metrics["saved"] = 0.0
    assert gallery.best_save(result) == 1
    result.cases[1].metrics["saved"] = 0.0
    with pytest.raises(ValueError, match="no shot was saved"):
        gallery.best_save(result)


def test_a_gif_decodes_to_its_frames_and_holds_the_last(tmp_path):
    """One palette, unchanged pixels sent as transparent: read back, every frame is the frame given
    (to the palette's rounding), the moving square is where it was, and the last frame is held."""
    yy, xx = np.mgrid[0:40, 0:64]
    floor = np.stack([100 + xx, 110 + yy, 120 + (xx + yy) // 2], axis=-1).astype(np.uint8)
    frames = []
    for k in range(5):
        frame = floor.copy()
        frame[10:20, 5 + 8 * k:15 + 8 * k] = (200, 30, 30)
        frames.append(frame)
    path = tmp_path / "deep" / "x.gif"
    gallery.write_gif(frames, path, fps=10.0, hold_s=1.5)
    image = Image.open(path)
    assert image.n_frames == 5
    for k, frame in enumerate(frames):
        image.seek(k)
        got = np.asarray(image.convert("RGB")).astype(int)
        assert np.abs(got - frame).max() <= 16 and np.abs(got - frame).mean() < 4, k
        red = (got[..., 0] > 170) & (got[..., 1] < 60)
        assert red.sum() == 100 and red[10:20, 5 + 8 * k:15 + 8 * k].all(), k
        assert image.info["duration"] == (1500 if k == 4 else 100)
    assert not list(path.parent.glob("*.part"))


def test_bad_options_exit_2_with_a_message(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    for argv, said in ((["--out", str(blocker)], "exists and is not a folder"),
                       (["--out", str(blocker / "sub")], "cannot be made"),
                       (["--size", "8x8"], "at least 16x16"),
                       (["--only", "nope"], "invalid choice")):
        done = subprocess.run([sys.executable, str(SCRIPT), *argv], capture_output=True, text=True, timeout=120)
        assert done.returncode == 2, argv
        assert said in done.stderr and "Traceback" not in done.stderr, done.stderr


@pytest.fixture(scope="module")
def egl():
    from wmrsim.render import probe_backend

    reason = probe_backend("egl", timeout=60.0)
    if reason is not None:
        pytest.skip(f"EGL offscreen rendering is not available here ({reason})")


def test_a_tiny_still_is_written_into_a_new_folder_and_is_not_blank(egl, tmp_path):
    out = tmp_path / "not" / "there"
    done = subprocess.run([sys.executable, str(SCRIPT), "--out", str(out), "--only", "skid_turn_in_place",
                           "--size", "160x100", "--still"],
                          env={**os.environ, "MUJOCO_GL": "egl"}, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert [p.name for p in out.iterdir()] == ["skid_turn.png"]
    assert f"wrote {out / 'skid_turn.png'}" in done.stdout
    assert "wmrsim run skid_turn_in_place --video out.mp4" in done.stdout
    image = np.asarray(Image.open(out / "skid_turn.png").convert("RGB"))
    assert image.shape == (100, 160, 3)
    assert image.std() > 5.0 and len(np.unique(image.reshape(-1, 3), axis=0)) > 10
    yellow = (image[..., 0] > 180) & (image[..., 1] > 140) & (image[..., 2] < 90)  # the skid-steer's body
    assert yellow.sum() > 20
