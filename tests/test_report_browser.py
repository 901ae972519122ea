"""The HTML report of a real run, opened in a real browser (headless Chromium).

``wmrsim run --output DIR --report --video DIR/case_0.mp4`` on 1 s of parking; then Chromium
loads a copy of the page with a small script that waits for every video's metadata and writes,
into the DOM, each image's naturalWidth and each video's readyState (read back with
``--dump-dom``), and takes a screenshot that must not be blank. The same check on a copy with a
broken plot and a truncated video must report both, so the check itself can fail.

Needs Debian's ``chromium`` package (``apt-get install chromium``; ``.ci/run`` installs it);
skipped with that reason where no Chromium is found.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from wmrsim.cli import main

pytest.importorskip("matplotlib")
pytest.importorskip("imageio_ffmpeg")

CHROMIUM = next((shutil.which(name) for name in ("chromium", "chromium-browser", "google-chrome")
                 if shutil.which(name)), None)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no Chromium found: apt-get install chromium "
                                                          "(Debian) to test the report in a real browser")

SCENARIO = """\
name: browser-parking
description: 1 s of polar parking, for the browser test
duration: 1.0
timestep: 0.002
control_period: 0.01
start: [0.8, 0.4, 0.0]
task: {type: pose, goal: [0.0, 0.0, 0.0]}
controller: {type: polar_pose}
score: {path_length: {min: 0.05}}
"""

#: waits for every <video>'s metadata (or error), then writes what loaded into <pre id=wmrsim-check>
CHECK_SCRIPT = """<script>
window.addEventListener('load', function () {
  var imgs = Array.from(document.images), vids = Array.from(document.querySelectorAll('video'));
  function done() {
    var r = {page: [document.documentElement.scrollWidth, window.innerWidth],
             images: imgs.map(function (i) { return [i.getAttribute('src'), i.naturalWidth]; }),
             videos: vids.map(function (v) {
               return [v.getAttribute('src'), v.readyState, v.videoWidth, v.error ? v.error.code : 0]; })};
    var pre = document.createElement('pre'); pre.id = 'wmrsim-check'; pre.textContent = JSON.stringify(r);
    document.body.appendChild(pre);
  }
  var pending = vids.filter(function (v) { return v.readyState < 1 && !v.error; });
  var left = pending.length;
  if (!left) { done(); return; }
  pending.forEach(function (v) {
    function one() { if (--left === 0) done(); }
    v.addEventListener('loadedmetadata', one, {once: true});
    v.addEventListener('error', one, {once: true});
    v.load();
  });
});
</script>"""


def _chromium(*args: str, profile: Path) -> subprocess.CompletedProcess:
    return subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                           f"--user-data-dir={profile}", "--virtual-time-budget=15000", *args],
                          capture_output=True, text=True, timeout=180)


def _loaded(directory: Path, profile: Path) -> dict:
    page = directory / "report.html"
    check = directory / "report_check.html"
    check.write_text(page.read_text().replace("</body>", CHECK_SCRIPT + "</body>"))
    dom = _chromium("--window-size=1024,1400", "--dump-dom", check.as_uri(), profile=profile).stdout
    found = re.search(r'<pre id="wmrsim-check">(.*?)</pre>', dom, re.S)
    assert found, f"the check script never reported; DOM starts {dom[:300]!r}"
    return json.loads(found.group(1))


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("browser")
    (root / "scenario.yaml").write_text(SCENARIO)
    out = root / "run"
    code = main(["run", str(root / "scenario.yaml"), "--output", str(out), "--report", "--video",
                 str(out / "case_0.mp4"), "--size", "160x120", "--fps", "10", "--fast", "--no-progress"])
    assert code == 0 and (out / "report.html").is_file()
    return out


def test_every_plot_decodes_and_the_video_loads_in_chromium(report_dir, tmp_path):
    loaded = _loaded(report_dir, tmp_path / "profile")
    assert sorted(src for src, _ in loaded["images"]) == ["errors.png", "torques.png", "velocities.png", "xy.png"]
    assert all(width == 800 for _, width in loaded["images"]), loaded["images"]  # the plots are 800 px wide
    ((src, ready, width, error),) = loaded["videos"]
    assert (src, error, width) == ("case_0.mp4", 0, 160) and ready >= 1  # HAVE_METADATA at least
    scroll_width, inner_width = loaded["page"]
    assert scroll_width <= inner_width, "the page is wider than a 1024 px window (the metrics table?)"

    # the same check on a copy with a broken plot and a truncated video reports both
    broken = tmp_path / "broken"
    shutil.copytree(report_dir, broken)
    (broken / "xy.png").write_bytes(b"not a png")
    video = broken / "case_0.mp4"
    video.write_bytes(video.read_bytes()[:200])
    loaded = _loaded(broken, tmp_path / "profile")
    assert dict(loaded["images"])["xy.png"] == 0 and dict(loaded["images"])["errors.png"] == 800
    ((_, ready, width, error),) = loaded["videos"]
    assert error != 0 or ready == 0


def test_a_screenshot_of_the_report_is_not_blank(report_dir, tmp_path):
    from PIL import Image

    shot = tmp_path / "report.png"
    _chromium("--window-size=1024,1400", f"--screenshot={shot}", (report_dir / "report.html").as_uri(),
              profile=tmp_path / "profile")
    image = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    assert image.shape[:2] == (1400, 1024)
    not_white = np.any(image < 235, axis=2)
    assert not_white.mean() > 0.05, "the page is (almost) blank"
    # the plots are there: the XY plot's case colour (tab10 blue) covers more than a few pixels
    blue = np.all(np.abs(image - [31, 119, 180]) < 25, axis=2)
    assert blue.sum() > 500
