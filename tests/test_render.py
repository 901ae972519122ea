"""Offscreen video: frames replayed from the recorded qpos through real EGL (CPU here), small size.

No golden pixels: frame counts, shapes, "not blank", frames that change exactly when the robot
moves, the overlay geometry, and files that read back.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import replace

import imageio.v3 as iio
import mujoco
import numpy as np
import pytest

from wmrsim import render
from wmrsim.kinematics import Pose
from wmrsim.overlays import Arc, Arrow

SMALL = dict(width=64, height=48)


def _case(short_run):
    scenario, result = short_run
    return scenario, result.cases[0].trajectory, scenario.starts[0]


@pytest.mark.parametrize("duration, dt, fps", [(1.0, 0.002, 10.0), (2.5, 0.001, 30.0), (1.0, 0.01, 7.5), (0.3, 0.001, 1.0)])
def test_frame_samples_resample_the_recorded_times(duration, dt, fps):
    t = np.arange(round(duration / dt) + 1) * dt
    idx = render.frame_samples(t, fps)
    assert len(idx) == math.floor(duration * fps + 1e-9) + 1
    assert abs(len(idx) - duration * fps) <= 1.0
    frame_t = np.arange(len(idx)) / fps
    # each frame shows the last sample at or before its time, never a later one
    assert np.all(t[idx] <= frame_t + 1e-9) and np.all(frame_t - t[idx] < dt - 1e-9)
    assert idx[-1] == len(t) - 1 or frame_t[-1] < t[-1]


@pytest.mark.parametrize("fast", [False, True])
def test_frames_count_shape_and_not_blank(short_run, fast):
    scenario, traj, start = _case(short_run)
    fps = 10.0
    options = render.VideoOptions(fps=fps, fast=fast, **SMALL)
    frames = list(render.render_frames(scenario, traj, start=start, options=options))
    duration = traj.t[-1] - traj.t[0]
    assert abs(len(frames) - duration * fps) <= 1
    assert len(frames) == 11
    for frame in frames:
        assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8
        assert frame.std() > 5.0  # not one flat colour
        assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10
        assert 20 < frame.mean() < 245  # neither black nor white


def test_consecutive_frames_differ_exactly_while_the_robot_moves(short_run):
    """Close free camera, no text or trail: a frame changes iff P moved (>= 1 px) since the last."""
    scenario, traj, start = _case(short_run)
    options = render.VideoOptions(camera="free", elevation=-90.0, distance=1.0, lookat=(0.7, 0.35), fps=10.0,
                                  text=False, trail=False, **SMALL)
    frames = np.array(list(render.render_frames(scenario, traj, start=start, options=options)), dtype=float)
    idx = render.frame_samples(traj.t, options.fps)
    moved = np.hypot(np.diff(traj.x[idx]), np.diff(traj.y[idx])) + np.abs(np.diff(np.unwrap(traj.theta[idx]))) * 0.2
    change = np.abs(np.diff(frames, axis=0)).mean(axis=(1, 2, 3))
    assert np.count_nonzero(moved > 0.02) >= 4, "the robot should move in this run"
    assert np.all(change[moved > 0.02] > 0.0)

    still = replace(traj, qpos=np.repeat(traj.qpos[:1], len(traj), axis=0),
                    x=np.full(len(traj), traj.x[0]), y=np.full(len(traj), traj.y[0]))
    frames = np.array(list(render.render_frames(scenario, still, start=start, options=options)), dtype=float)
    assert np.abs(np.diff(frames, axis=0)).max() == 0.0, "a robot that does not move gives identical frames"


def test_mp4_reads_back_with_imageio(short_run, tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    scenario, traj, start = _case(short_run)
    info = render.render_case(scenario, traj, tmp_path / "case.mp4", start=start,
                              options=render.VideoOptions(fps=5.0, progress=False, **SMALL), title="t")
    frames = iio.imread(tmp_path / "case.mp4", index=None, plugin="FFMPEG")
    assert info.frames == 6 == len(frames)
    assert frames.shape[1:] == (48, 64, 3)
    assert frames.std() > 5.0
    assert iio.immeta(tmp_path / "case.mp4", plugin="FFMPEG")["fps"] == pytest.approx(5.0)


def test_gif_option_reads_back(short_run, tmp_path):
    scenario, traj, start = _case(short_run)
    info = render.render_case(scenario, traj, tmp_path / "case.gif", start=start,
                              options=render.VideoOptions(camera="tracking", fps=4.0, **SMALL))
    frames = iio.imread(tmp_path / "case.gif", index=None)
    assert info.frames == 5 == len(frames)
    assert frames.shape[1:3] == (48, 64)


def _scene(short_run):
    scenario, traj, start = _case(short_run)
    replay = render.Replay(scenario, traj, start)
    scene = mujoco.MjvScene(replay.model, maxgeom=1000)
    mujoco.mjv_updateScene(replay.model, replay.data, mujoco.MjvOption(), mujoco.MjvPerturb(), mujoco.MjvCamera(),
                           mujoco.mjtCatBit.mjCAT_ALL, scene)
    return replay, scene


def _ends(geom) -> tuple[np.ndarray, np.ndarray]:
    """Start and end of a connector geom: pos, and pos + length along its z axis."""
    start = np.array(geom.pos)
    return start, start + np.array(geom.mat).reshape(3, 3)[:, 2] * geom.size[2]


def test_overlay_geoms_sit_where_the_shapes_say(short_run):
    replay, scene = _scene(short_run)
    n0 = scene.ngeom
    goal = Arrow(Pose(0.5, -0.2, 2.0), length=0.3)
    render.add_shape(scene, goal, width_px=2.0)
    assert scene.ngeom == n0 + 1
    arrow = scene.geoms[n0]
    assert arrow.type == mujoco.mjtGeom.mjGEOM_ARROW
    a, b = _ends(arrow)
    np.testing.assert_allclose(a[:2], [0.5, -0.2], atol=1e-6)  # mjvGeom stores float32
    np.testing.assert_allclose(b[:2], [0.5 + 0.3 * math.cos(2.0), -0.2 + 0.3 * math.sin(2.0)], atol=1e-6)

    xy = np.column_stack([replay.traj.x[::100], replay.traj.y[::100]])
    render.add_polyline(scene, xy, render.TRAIL_RGBA, width_px=2.0)
    assert scene.ngeom == n0 + 1 + len(xy) - 1
    for k in range(len(xy) - 1):
        geom = scene.geoms[n0 + 1 + k]
        assert geom.type == mujoco.mjtGeom.mjGEOM_LINE
        a, b = _ends(geom)
        np.testing.assert_allclose(a, [*xy[k], render.OVERLAY_Z], atol=1e-6)
        np.testing.assert_allclose(b, [*xy[k + 1], render.OVERLAY_Z], atol=1e-6)


def test_an_arc_becomes_line_segments_on_the_circle(short_run):
    replay, scene = _scene(short_run)
    n0 = scene.ngeom
    arc = Arc(center=(0.3, 0.1), radius=0.8, start=0.0, end=math.pi)
    render.add_shape(scene, arc, width_px=2.0)
    assert scene.ngeom - n0 == len(arc.xy()) - 1
    for k in range(n0, scene.ngeom):
        for end in _ends(scene.geoms[k]):
            assert math.hypot(end[0] - 0.3, end[1] - 0.1) == pytest.approx(0.8, abs=1e-6)


def test_a_full_scene_drops_overlays_with_a_warning(short_run):
    replay, scene = _scene(short_run)
    room = scene.maxgeom - scene.ngeom
    with pytest.warns(RuntimeWarning, match="full"):
        render.add_polyline(scene, np.zeros((room + 5, 2)), render.TRAIL_RGBA, width_px=1.0)
    assert scene.ngeom == scene.maxgeom


def test_task_overlays_and_arc_points(short_run):
    scenario, _, _ = _case(short_run)
    shapes = render.make_task(scenario).overlays(0.0)
    assert shapes == [Arrow(Pose(0.0, 0.0, 0.0))]
    arc = Arc(center=(1.0, -2.0), radius=0.5, start=-math.pi / 2, end=math.pi / 2)
    pts = arc.xy()
    np.testing.assert_allclose(np.hypot(pts[:, 0] - 1.0, pts[:, 1] + 2.0), 0.5, atol=1e-12)
    np.testing.assert_allclose(pts[[0, -1]], [[1.0, -2.5], [1.0, -1.5]], atol=1e-12)
    assert np.max(np.hypot(*np.diff(pts, axis=0).T)) <= 0.02 + 1e-12


def test_text_is_drawn_in_the_top_left_corner_only():
    frame = np.full((240, 320, 3), 128, dtype=np.uint8)
    out = render.draw_text(frame, ["t =   1.00 s   position error 0.123 m"])
    changed = np.any(out != frame, axis=2)
    rows, cols = np.nonzero(changed)
    assert changed.any() and (out > 220).all(axis=2).any()  # white glyphs
    assert rows.max() < 240 // 3 and cols.min() < 20  # a box at the top left
    assert not changed[-40:, :].any()


def test_bad_options_are_refused_with_the_expected_values(short_run, tmp_path):
    scenario, traj, start = _case(short_run)
    with pytest.raises(render.RenderError, match="top_down, tracking, free, arena"):
        render.VideoOptions(camera="side")
    with pytest.raises(render.RenderError, match="positive"):
        render.VideoOptions(fps=0.0)
    with pytest.raises(render.RenderError, match=r"\.mp4 or \.gif"):
        render.render_case(scenario, traj, tmp_path / "a.avi", start=start, options=render.VideoOptions(**SMALL))
    with pytest.raises(render.RenderError, match="even"):
        render.render_case(scenario, traj, tmp_path / "a.mp4", start=start,
                           options=render.VideoOptions(width=65, height=48))
    with pytest.raises(render.RenderError, match="offscreen buffer 1280x960"):
        render.render_case(scenario, traj, tmp_path / "a.mp4", start=start,
                           options=render.VideoOptions(width=1920, height=1080))
    assert not list(tmp_path.iterdir()), "no file is created for a refused render"


def test_fallback_picks_a_working_backend_or_says_what_to_install():
    failed = render.BackendUnavailable("egl", "no EGL device")
    assert render.fallback_backend(failed, probe=lambda b: None) == "osmesa"
    with pytest.raises(render.RenderError) as err:
        render.fallback_backend(failed, probe=lambda b: "libOSMesa.so not found")
    message = str(err.value)
    assert "egl: no EGL device" in message and "osmesa: libOSMesa.so not found" in message
    assert "apt-get install" in message and "libosmesa6" in message


def test_without_egl_the_cli_falls_back_or_exits_2(recorded_dir, tmp_path):
    """EGL broken on purpose (glvnd finds no vendor library): OSMesa, or exit 2 saying what to install."""
    env = dict(os.environ, __EGL_VENDOR_LIBRARY_FILENAMES=str(tmp_path / "no-vendor.json"), MUJOCO_GL="egl")
    env.pop("PYOPENGL_PLATFORM", None)
    video = tmp_path / "v.gif"
    proc = subprocess.run(
        [sys.executable, "-m", "wmrsim.cli", "render", str(recorded_dir), "--video", str(video), "--size", "32x24",
         "--fps", "2"], env=env, capture_output=True, text=True, timeout=300)
    assert "Traceback" not in proc.stderr
    if proc.returncode == 0:  # a machine with OSMesa
        assert "falling back to osmesa" in proc.stderr and video.is_file()
    else:
        assert proc.returncode == 2, proc.stderr
        assert "no GL backend works" in proc.stderr and "apt-get install" in proc.stderr
        assert not video.exists()


def test_trail_follows_the_recorded_path_one_point_per_centimetre(short_run):
    _, traj, _ = _case(short_run)
    idx = render.trail_samples(traj, spacing=0.01)
    assert idx[0] == 0 and np.all(np.diff(idx) > 0) and idx[-1] < len(traj)
    gaps = np.hypot(np.diff(traj.x[idx]), np.diff(traj.y[idx]))
    step = np.max(np.hypot(np.diff(traj.x), np.diff(traj.y)))  # largest move in one physics step
    assert np.all(gaps <= 0.01 + step + 1e-12) and np.all(gaps[1:] >= 0.01 - step - 1e-12)
    length = np.sum(np.hypot(np.diff(traj.x), np.diff(traj.y)))
    assert len(idx) == pytest.approx(length / 0.01, abs=2)
    assert len(render.trail_samples(traj, spacing=1e-6, max_points=50)) <= 51


class _Path:
    """A stand-in for a Trajectory: frame_region reads only t, x and y."""

    def __init__(self, x, y):
        self.x, self.y = np.asarray(x, float), np.asarray(y, float)
        self.t = np.linspace(0.0, 1.0, len(self.x))


class _NoShapes:
    def overlays(self, t):
        return []

    def run_overlays(self, traj, i):
        return []


def test_top_down_frames_the_covered_region_and_scales_with_it():
    """The framed extent is the path's bounding box plus the margin, and the camera distance
    grows in proportion to it: a 6 m path is filmed from 4x as far as a 1.5 m one."""
    fovy, aspect = 45.0, 640 / 480
    distances = []
    for length in (1.5, 6.0):
        center, half = render.frame_region(_Path([0.0, length], [1.0, 1.0 + length / 2]), _NoShapes(), margin=0.0,
                                           min_half=0.1)
        np.testing.assert_allclose(center, [length / 2, 1.0 + length / 4])
        np.testing.assert_allclose(half, [length / 2, length / 4])
        cam = render.top_down_camera(center, half, fovy_deg=fovy, aspect=aspect)
        visible_half_height = cam.distance * math.tan(math.radians(fovy) / 2)
        # the wider side fits exactly: x spans the frame's width, y lies inside its height
        assert visible_half_height * aspect == pytest.approx(half[0])
        assert visible_half_height >= half[1]
        assert (cam.lookat[0], cam.lookat[1], cam.elevation) == (center[0], center[1], -90.0)
        distances.append(cam.distance)
    assert distances[1] / distances[0] == pytest.approx(4.0)
    # a robot that barely moves: the frame keeps min_half, the goal arrow counts too
    center, half = render.frame_region(_Path([0.0, 0.01], [0.0, 0.0]), _NoShapes())
    np.testing.assert_allclose(half, [render.FRAME_MIN_HALF] * 2)
    task = type("T", (), {"overlays": lambda self, t: [Arrow(Pose(2.0, 0.0, 0.0), length=0.3)]})()
    center, half = render.frame_region(_Path([0.0, 0.01], [0.0, 0.0]), task)
    assert center[0] - half[0] <= -render.FRAME_MARGIN + 1e-12 and center[0] + half[0] >= 2.3 + render.FRAME_MARGIN - 1e-12


def test_top_down_shows_robot_and_goal_large_and_inside_the_frame(short_run):
    """Against the arena's fixed 7 m camera, the framed top-down view shows the same robot and goal
    arrow at least 10x larger in pixels, and never cuts the robot at the frame's edge."""
    scenario, traj, start = _case(short_run)

    def pixels(camera):
        frames = list(render.render_frames(scenario, traj, start=start,
                                           options=render.VideoOptions(camera=camera, fps=2.0, text=False, fast=True)))
        img = np.stack(frames).astype(int)
        red = (img[..., 0] > 150) & (img[..., 1] < 90) & (img[..., 2] < 90)  # the chassis
        green = (img[..., 1] > 90) & (img[..., 0] < 80) & (img[..., 2] < 80)  # the goal arrow
        return red, green

    red_top, green_top = pixels("top_down")
    red_arena, green_arena = pixels("arena")
    assert red_arena.sum(axis=(1, 2)).min() > 0 and green_arena.sum() > 0
    assert red_top.sum(axis=(1, 2)).min() > 10 * red_arena.sum(axis=(1, 2)).max()
    assert green_top.sum() > 10 * green_arena.sum()
    edges = np.concatenate([red_top[:, 0, :], red_top[:, -1, :], red_top[:, :, 0], red_top[:, :, -1]], axis=1)
    assert not edges.any(), "the robot is cut by the frame's edge"


def test_the_default_quality_skips_only_what_a_viewer_cannot_see(short_run):
    """The default video: a 1024 shadow map and no floor reflection pass, 4x multisampling kept;
    `full` is MuJoCo's own; `fast` drops the multisampling. The default frame is within half a grey
    level of MuJoCo's on average (measured: 0.02)."""
    import mujoco

    scenario, result = short_run
    traj = result.cases[0].trajectory
    frames = {}
    for name, extra in (("full", {"full": True}), ("default", {}), ("fast", {"fast": True})):
        replay = render.Replay(scenario, traj, scenario.starts[0])
        render.apply_quality(replay.model, render.VideoOptions(**extra))
        quality = replay.model.vis.quality
        expected = {"full": (4096, 4, True), "default": (1024, 4, False), "fast": (1024, 0, False)}[name]
        assert (quality.shadowsize, quality.offsamples, bool(replay.model.mat_reflectance.max() > 0)) == expected
        with mujoco.Renderer(replay.model, 120, 160) as renderer:
            replay.show(len(traj) // 2)
            renderer.update_scene(replay.data, camera=f"{replay.robot.prefix}tracking")
            frames[name] = renderer.render().astype(float)
    assert np.abs(frames["default"] - frames["full"]).mean() < 0.5
    assert np.abs(frames["fast"] - frames["full"]).mean() > np.abs(frames["default"] - frames["full"]).mean()


def test_a_long_render_off_a_terminal_prints_progress_lines(short_run, tmp_path, capsys, monkeypatch):
    """Off a terminal (capsys is no tty) a render of LONG_RENDER_FRAMES frames or more prints plain
    progress lines to stderr, ending on the last frame, where a bar would write carriage returns."""
    scenario, result = short_run
    traj = result.cases[0].trajectory
    monkeypatch.setattr(render, "LONG_RENDER_FRAMES", 5)
    options = render.VideoOptions(width=64, height=48, fps=10.0 / max(traj.t[-1], 1e-9), text=False, fast=True)
    done = render.render_case(scenario, traj, tmp_path / "p.gif", start=scenario.starts[0], options=options)
    err = capsys.readouterr().err
    assert f"render: p.gif {done.frames}/{done.frames} frames" in err and "\r" not in err


@pytest.mark.parametrize("name, case", [("goalkeeper_shots", 6), ("parking", 2), ("car_parking", 0)])
def test_top_down_keeps_the_robot_the_goal_net_and_the_slot_in_the_frame_below_the_text(name, case):
    """Every point the view must show (the robot's outline at its recorded poses, the ball, a goal's
    posts and net, a slot's parked cars: render.framed_points), projected through the top-down
    pinhole camera, lies inside the frame and below the text band."""
    import wmrsim
    from wmrsim.runner import simulate

    scenario = wmrsim.load_scenario(name, overrides=["duration=1.0"] + (["task.transient=0.0"] if name != "car_parking" else []))
    traj, _ = simulate(scenario, scenario.starts[case], case=case)
    replay = render.Replay(scenario, traj, scenario.starts[case], case)
    options = render.VideoOptions(width=640, height=400)
    band = 0.15
    cam = render._camera(replay, options, band=band)
    points = render.framed_points(replay)
    tan = math.tan(math.radians(replay.model.vis.global_.fovy) / 2.0)
    half_h = (cam.distance - points[:, 2]) * tan  # the view's half-height at each point's height
    dx, dy = points[:, 0] - cam.lookat[0], points[:, 1] - cam.lookat[1]
    assert np.all(np.abs(dx) <= half_h * options.width / options.height + 1e-9)
    assert np.all(dy >= -half_h - 1e-9) and np.all(dy <= half_h * (1.0 - 2.0 * band) + 1e-9)
    if name == "goalkeeper_shots":  # the goal's posts and net stand off the floor and are framed
        assert np.any((points[:, 2] > 0.1) & (points[:, 0] < 0.2))


def test_the_heading_arrow_runs_from_the_robot_s_middle_out_through_its_front():
    outline = np.array([[-0.2, -0.15, 0.0], [0.1, 0.15, 0.25]])  # back, front; top at 0.25 m
    arrow, z = render.heading_arrow(render.Pose(1.0, 2.0, math.pi / 2), outline)
    assert arrow.pose.x == pytest.approx(1.0) and arrow.pose.y == pytest.approx(2.0 - 0.05)  # the middle
    assert arrow.pose.theta == pytest.approx(math.pi / 2)
    assert arrow.length * render.MJ_ARROW_DRAWN == pytest.approx(0.15 + 0.06)  # 6 cm past the front
    assert z == pytest.approx(0.26)
