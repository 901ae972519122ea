"""Offscreen video of one recorded case, made after the run by replaying its recorded states.

The world is rebuilt from the scenario (``world.build_world`` with the task's ``decorate``), and the
recorded ``qpos`` is replayed with ``mj_forward``: rendering never runs inside the control loop.
Frames are resampled from the recorded times at the requested fps: frame k shows the last sample
at or before t0 + k/fps, for k = 0 .. floor(duration * fps), so the final state is always shown.

Overlays are user geoms added to the ``mjvScene`` after ``update_scene``: the robot's trail, an
arrow on top of it along its heading, and the task's floor shapes from ``Task.overlays(t)`` (goal
arrow, reference, goalkeeper arc; see ``wmrsim.overlays``). A text block (scenario, case, time,
the main error signal and metric) is drawn into the frame with Pillow, which imageio already
depends on; the verdict it shows is the case's own (``wmrsim.verdicts``), and a scenario's
aggregate comes on a line of its own.

GL backend: ``import wmrsim`` sets MUJOCO_GL=egl unless it is set. mujoco fixes its backend when it
is imported, so when the backend fails :func:`render_or_fallback` probes the others (EGL, OSMesa) in
child processes and reruns the render in one that works, after a one-line notice; with none it
raises :class:`RenderError` saying what to install (exit 2 in the CLI).

Encoding: MP4 (H.264) through imageio's FFMPEG plugin (``pip install 'wmrsim[video]'``, which
brings imageio-ffmpeg and tqdm) or GIF through Pillow. Long renders show a tqdm progress bar.
"""

from __future__ import annotations

import functools
import itertools
import math
import time
import os
import subprocess
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from wmrsim.kinematics import Pose
from wmrsim.metrics import METRICS
from wmrsim.overlays import Arc, Arrow, Polyline, Shape
from wmrsim.robots import ROBOTS
from wmrsim.scenario import Scenario
from wmrsim.signals import error_signals
from wmrsim.tasks import TASKS, Task
from wmrsim.trajectory import Trajectory
from wmrsim.world import MARKER_GROUP, build_world

CAMERAS = ("top_down", "tracking", "free", "arena")
VIDEO_SUFFIXES = (".mp4", ".gif")
GL_BACKENDS = ("egl", "osmesa")
#: renders with at least this many frames show a progress bar (on a terminal)
LONG_RENDER_FRAMES = 60
#: set in a fallback child so that it does not fall back again
_CHILD_ENV = "WMRSIM_RENDER_FALLBACK_CHILD"
INSTALL_HINT = (
    "offscreen rendering needs EGL or OSMesa. Install one of them: EGL with a GPU driver, or Mesa's "
    "software EGL (Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri), or OSMesa "
    "(apt-get install libosmesa6); then run again (MUJOCO_GL=egl or MUJOCO_GL=osmesa picks one)"
)
TRAIL_RGBA = (0.1, 0.35, 0.9, 1.0)
#: shadow map size [px] of the default and ``fast`` videos (MuJoCo's default, ``full``: 4096)
FAST_SHADOWSIZE = 1024
#: height [m] of floor overlays above the floor plane (clear of z-fighting, under the robot)
OVERLAY_Z = 0.004
#: ``top_down`` framing: margin [m] that :func:`frame_region` adds around the covered region by
#: default (about a robot's footprint and a bit), and the smallest half-extent [m] shown, so a robot
#: that barely moves is not filmed in close-up
FRAME_MARGIN = 0.45
FRAME_MIN_HALF = 0.75
#: ``top_down`` framing: clear floor [m] between the frame's edge and what it must show (the robot's
#: outline wherever it went, the path, the task's shapes, the goal's posts and net, a slot's boxes)
FRAME_PAD = 0.2
#: the geom groups a video draws and the framing counts (the task markers' group 2 is drawn as overlays)
DRAWN_GROUPS = (0, 1)
#: the heading arrow on top of the robot (:func:`heading_arrow`)
HEADING_RGBA = (1.0, 1.0, 1.0, 1.0)
#: the part of a connector's length that MuJoCo (4.1, classic renderer) draws as an ``mjGEOM_ARROW``:
#: an arrow from a to b ends about halfway (measured: 0.14 m of 0.3, 0.48 m of 1.0)
MJ_ARROW_DRAWN = 0.5


class RenderError(Exception):
    """A render that cannot be done as asked (bad option, missing extra, no GL). CLI exit 2."""


class BackendUnavailable(RenderError):
    """The GL backend of this process cannot open an offscreen context."""

    def __init__(self, backend: str, reason: str) -> None:
        self.backend, self.reason = backend, reason
        super().__init__(f"the {backend} GL backend is not available ({reason})")


def apply_quality(model: mujoco.MjModel, options: "VideoOptions") -> None:
    """Set the replay model's rendering quality for ``options`` (see :class:`VideoOptions`)."""
    if options.full and not options.fast:
        return
    model.vis.quality.shadowsize = FAST_SHADOWSIZE
    model.mat_reflectance[:] = 0.0
    if options.fast:
        model.vis.quality.offsamples = 0


@dataclass(frozen=True)
class VideoOptions:
    """What a video looks like.

    ``camera``: ``top_down`` (straight down, framing the region the case covers: its path and the
    task's shapes, see :func:`frame_region`), ``arena`` (the arena's fixed camera, 7 m up, the
    whole floor), ``tracking`` (the robot's camera, which follows it) or ``free`` (orbit camera: ``azimuth`` and ``elevation`` [deg], ``distance`` [m]
    from ``lookat`` (x, y) [m]; unset distance and lookat frame the whole path).
    ``width`` x ``height`` [px] at most the model's offscreen buffer (1280 x 960); ``fps`` [1/s].
    ``progress``: None shows a bar for long renders on a terminal. Quality (:func:`apply_quality`):
    by default a 1024 shadow map instead of MuJoCo's 4096 and no floor reflection (MuJoCo draws the
    whole scene a second time for the floor's 5% reflectance), with MuJoCo's 4x multisampling: about
    2.1x quicker on a CPU (llvmpipe), and a frame that differs from MuJoCo's by 0.02 grey levels on
    average (docs/guide.md shows them side by side). ``fast``: no multisampling either (jagged
    edges; about 2.7x). ``full``: MuJoCo's own quality (4096 shadow map, the reflection).
    ``heading``: a white arrow on top of the robot along its heading (:func:`heading_arrow`).
    """

    camera: str = "top_down"
    width: int = 640
    height: int = 480
    fps: float = 30.0
    azimuth: float = 90.0
    elevation: float = -50.0
    distance: float | None = None
    lookat: tuple[float, float] | None = None
    trail: bool = True
    text: bool = True
    progress: bool | None = None
    fast: bool = False
    heading: bool = True
    full: bool = False

    def __post_init__(self) -> None:
        if self.camera not in CAMERAS:
            raise RenderError(f"camera {self.camera!r}: expected one of {', '.join(CAMERAS)}")
        if self.width < 16 or self.height < 16:
            raise RenderError(f"resolution {self.width}x{self.height}: expected at least 16x16 pixels")
        if not (math.isfinite(self.fps) and self.fps > 0):
            raise RenderError(f"fps {self.fps}: expected a positive number of frames per second")
        if self.distance is not None and not self.distance > 0:
            raise RenderError(f"distance {self.distance}: expected a positive distance [m]")


@dataclass(frozen=True)
class RenderInfo:
    """What :func:`render_case` wrote: ``frames`` frames of ``width`` x ``height`` at ``fps``."""

    path: Path
    frames: int
    width: int
    height: int
    fps: float
    seconds: float


# ----- frames from a recorded trajectory -------------------------------------------------------
def frame_samples(t: np.ndarray, fps: float) -> np.ndarray:
    """Index of the recorded sample shown in each frame: the last one at or before t0 + k/fps.

    k runs over 0 .. floor((t_end - t0) * fps), so a video of a run of duration T has
    floor(T * fps) + 1 frames and ends on the final state.
    """
    if len(t) == 0:
        raise RenderError("the trajectory is empty: nothing to render")
    n = int(math.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    times = t[0] + np.arange(n) / fps
    return np.clip(np.searchsorted(t, times + 1e-9, side="right") - 1, 0, len(t) - 1)


def trail_samples(traj: Trajectory, *, spacing: float = 0.01, max_points: int = 2000) -> np.ndarray:
    """Indices of the recorded samples that draw the trail: one per ``spacing`` [m] of path (coarser
    if the path would need more than ``max_points``), so the trail follows the recorded path at any fps."""
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(traj.x), np.diff(traj.y)))])
    step = max(spacing, arc[-1] / max_points)
    idx = np.searchsorted(arc, np.arange(0.0, arc[-1], step))
    return np.unique(np.concatenate([[0], idx]))


def make_task(scenario: Scenario, case: int = 0) -> Task:
    """The scenario's task for case ``case`` (a goalkeeper shot picks its shot)."""
    return TASKS.get(scenario.task.type)(scenario.task.params).for_case(case)


class Replay:
    """The scenario's world rebuilt for one case, set to recorded states by ``show(i)``."""

    def __init__(self, scenario: Scenario, traj: Trajectory, start: Pose, case: int = 0) -> None:
        self.task = make_task(scenario, case)
        self.robot = ROBOTS.get(scenario.robot)()
        world = build_world(self.robot, start, timestep=scenario.timestep, decorate=self.task.decorate)
        self.model, self.data, self.traj = world.model, world.data, traj
        if traj.qpos.ndim != 2 or traj.qpos.shape[1] != self.model.nq:
            raise RenderError(
                f"the recorded qpos has shape {traj.qpos.shape}, the rebuilt world has nq={self.model.nq}: "
                "the scenario or the model changed since the run; run it again")

    def show(self, i: int) -> None:
        """Put the world in the recorded state of sample i (positions only; velocities zero)."""
        self.data.qpos[:] = self.traj.qpos[i]
        self.data.qvel[:] = 0.0
        mujoco.mj_forward(self.model, self.data)


def frame_region(traj: Trajectory, task: Task, *, margin: float = FRAME_MARGIN,
                 min_half: float = FRAME_MIN_HALF) -> tuple[np.ndarray, np.ndarray]:
    """(centre (x, y), half-extents (hx, hy)) [m] of what a case covers on the floor.

    The bounding box of the recorded path of P, of the task's shapes from the run (the ball's
    path) and of its shapes (goal arrow, reference, arc) at nine times over the run, grown by ``margin`` on every side (the robot's footprint),
    and each half-extent at least ``min_half``.
    """
    points = [np.column_stack([traj.x, traj.y])]
    run_shapes = task.run_overlays(traj, None) if hasattr(task, "run_overlays") else []  # duck-typed tasks
    points += [np.asarray(shape.xy(), dtype=float).reshape(-1, 2) for shape in run_shapes]
    for t in np.linspace(float(traj.t[0]), float(traj.t[-1]), 9):
        for shape in task.overlays(float(t)):
            if isinstance(shape, Arrow):
                points.append(np.array([shape.pose[:2], shape.tip()], dtype=float))
            elif isinstance(shape, (Polyline, Arc)):
                points.append(np.asarray(shape.xy(), dtype=float).reshape(-1, 2))
    xy = np.concatenate(points)
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    low, high = xy.min(axis=0), xy.max(axis=0)
    return (low + high) / 2.0, np.maximum((high - low) / 2.0 + margin, min_half)


def top_down_camera(center: np.ndarray, half: np.ndarray, *, fovy_deg: float, aspect: float) -> mujoco.MjvCamera:
    """A camera straight down on ``center`` (+x right, +y up) at the distance that fits ``half``.

    The floor seen at distance d spans d tan(fovy/2) vertically and aspect times that
    horizontally (aspect = width / height), so d = max(hy, hx / aspect) / tan(fovy/2).
    """
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [float(center[0]), float(center[1]), 0.0]
    cam.azimuth, cam.elevation = 90.0, -90.0
    cam.distance = max(float(half[1]), float(half[0]) / aspect) / math.tan(math.radians(fovy_deg) / 2.0)
    return cam


def _geom_corners(model: mujoco.MjModel, data: mujoco.MjData, geoms: Sequence[int]) -> np.ndarray:
    """(8 len(geoms), 3) world corners [m] of the geoms' bounding boxes (``geom_aabb``) in the current state."""
    if len(geoms) == 0:
        return np.zeros((0, 3))
    geoms = np.asarray(geoms, dtype=int)
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
    aabb = model.geom_aabb[geoms]
    local = aabb[:, None, :3] + signs[None] * aabb[:, None, 3:]
    rotated = np.einsum("gij,gkj->gki", data.geom_xmat[geoms].reshape(-1, 3, 3), local)
    return (data.geom_xpos[geoms][:, None, :] + rotated).reshape(-1, 3)


def _drawn(model: mujoco.MjModel, g: int) -> bool:
    return int(model.geom_group[g]) in DRAWN_GROUPS and float(model.geom_rgba[g][3]) > 0.0


def robot_outline(replay: Replay) -> np.ndarray:
    """(n, 3) corners [m] of the boxes around the robot's drawn geoms, in its own frame at the
    recorded start: x_R forward and y_R left of P, z up from the floor. Leaves the replay at sample 0."""
    model, data = replay.model, replay.data
    replay.show(0)
    root = model.body(replay.robot.prefix).id
    geoms = [g for g in range(model.ngeom) if model.body_rootid[model.geom_bodyid[g]] == root and _drawn(model, g)]
    corners = _geom_corners(model, data, geoms)
    x, y, theta = replay.robot.pose(data)
    c, s = math.cos(theta), math.sin(theta)
    dx, dy = corners[:, 0] - x, corners[:, 1] - y
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy, corners[:, 2]])


def framed_points(replay: Replay, *, max_poses: int = 2000, max_states: int = 400) -> np.ndarray:
    """(n, 3) points [m] a top-down view must show beside the path and the task's shapes.

    The robot's outline (:func:`robot_outline`) at up to ``max_poses`` recorded poses over the run
    (so a robot that turns in place or reverses is framed whole); the boxes of any other moving
    body's drawn geoms (a ball) in up to ``max_states`` recorded states; and the corners of the
    world's drawn static solids that stand off the floor (a goal's posts and net, a slot's parked
    cars; flat floor lines are left out). z is kept: a tall object looks larger from above
    (:func:`fit_region`). Leaves the replay at sample 0.
    """
    model, data, traj = replay.model, replay.data, replay.traj
    root = model.body(replay.robot.prefix).id
    others = [g for g in range(model.ngeom) if model.body_weldid[model.geom_bodyid[g]] != 0
              and model.body_rootid[model.geom_bodyid[g]] != root and _drawn(model, g)]
    moving = []
    if others:
        for i in np.unique(np.linspace(0, len(traj) - 1, min(len(traj), max_states)).astype(int)):
            replay.show(int(i))
            moving.append(_geom_corners(model, data, others))
    outline = robot_outline(replay)
    idx = np.unique(np.linspace(0, len(traj) - 1, min(len(traj), max_poses)).astype(int))
    c, s = np.cos(traj.theta[idx])[:, None], np.sin(traj.theta[idx])[:, None]
    x = traj.x[idx][:, None] + c * outline[:, 0] - s * outline[:, 1]
    y = traj.y[idx][:, None] + s * outline[:, 0] + c * outline[:, 1]
    robot = np.column_stack([x.ravel(), y.ravel(), np.broadcast_to(outline[:, 2], x.shape).ravel()])
    static = [g for g in range(model.ngeom) if model.body_weldid[model.geom_bodyid[g]] == 0 and _drawn(model, g)
              and int(model.geom_type[g]) not in (int(mujoco.mjtGeom.mjGEOM_PLANE), int(mujoco.mjtGeom.mjGEOM_HFIELD))]
    solids = [_geom_corners(model, data, [g]) for g in static]
    solids = [corners for corners in solids if np.ptp(corners[:, 2]) > 0.01]
    points = np.concatenate([robot, *moving, *solids])
    return points[np.all(np.isfinite(points), axis=1)]


def banded(center: np.ndarray, half: np.ndarray, *, band: float, aspect: float) -> tuple[np.ndarray, np.ndarray]:
    """The (centre, half-extents) [m] a camera must frame for the region (``center``, ``half``) to
    lie in the frame below its top ``band`` (a fraction of its height, kept for the text block).

    The visible half-height V = max(hy / (1 - band), hx / aspect), and the view's centre sits
    band V above the region's, so the region fits between the bottom edge and the band."""
    if not 0.0 <= band < 0.9:
        raise RenderError(f"text band {band:.3g}: expected a fraction of the frame's height below 0.9")
    v = max(float(half[1]) / (1.0 - band), float(half[0]) / aspect)
    return np.array([float(center[0]), float(center[1]) + band * v]), np.array([float(half[0]), v])


def fit_region(center: np.ndarray, half: np.ndarray, points: np.ndarray, *, fovy_deg: float, aspect: float,
               pad: float = FRAME_PAD, band: float = 0.0, iterations: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """What :func:`top_down_camera` must frame so that its view shows the region (``center``,
    ``half``) [m] and every (x, y, z) point of ``points`` with ``pad`` [m] of floor to spare, all
    of it below the top ``band`` of the frame (:func:`banded`).

    Seen from the camera, d above the view's centre c, a point at height z lies where its ray meets
    the floor: c + (p - c) d / (d - z); each pass grows the region to hold those and recomputes d.
    """
    low, high = np.asarray(center, float) - half, np.asarray(center, float) + half
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    for _ in range(iterations if len(points) else 0):
        c, h = banded((low + high) / 2.0, (high - low) / 2.0, band=band, aspect=aspect)
        d = top_down_camera(c, h, fovy_deg=fovy_deg, aspect=aspect).distance
        z = np.minimum(points[:, 2], 0.8 * d)
        seen = c + (points[:, :2] - c) * (d / (d - z))[:, None]
        new_low, new_high = np.minimum(low, seen.min(axis=0) - pad), np.maximum(high, seen.max(axis=0) + pad)
        if np.allclose(new_low, low, atol=1e-4) and np.allclose(new_high, high, atol=1e-4):
            break
        low, high = new_low, new_high
    return banded((low + high) / 2.0, (high - low) / 2.0, band=band, aspect=aspect)


def text_band(lines: Sequence[str], height: int) -> float:
    """The fraction of a frame ``height`` [px] high that :func:`draw_text` covers with ``lines``
    from the top, and a gap of the box's padding below it."""
    from PIL import Image, ImageDraw

    size = max(8, round(height / 30))
    pad = max(2, size // 3)
    draw = ImageDraw.Draw(Image.new("RGB", (8, 8)))
    bottom = draw.multiline_textbbox((2 * pad, 2 * pad), "\n".join(lines), font=_font(size))[3]
    return min(0.5, (bottom + 2 * pad) / height)


def heading_arrow(pose: Pose, outline: np.ndarray) -> tuple[Arrow, float]:
    """The robot's heading at ``pose`` (P's pose): an arrow drawn from the middle of its
    outline (:func:`robot_outline`) out through its front by 6 cm, and the height [m] to draw it at
    (just above the robot's top). Its ``length`` is what :func:`add_arrow` needs for that drawn
    length (:data:`MJ_ARROW_DRAWN`)."""
    back, front = float(outline[:, 0].min()), float(outline[:, 0].max())
    mid = (back + front) / 2.0
    x, y, theta = pose
    tail = Pose(x + mid * math.cos(theta), y + mid * math.sin(theta), theta)
    drawn = front - mid + 0.06
    return (Arrow(tail, length=drawn / MJ_ARROW_DRAWN, label="heading", rgba=HEADING_RGBA),
            float(outline[:, 2].max()) + 0.01)


def _camera(replay: Replay, options: VideoOptions, *, band: float = 0.0) -> str | mujoco.MjvCamera:
    """The camera of ``options``; ``top_down`` keeps the top ``band`` of the frame for the text."""
    model = replay.model
    if options.camera == "top_down":
        fovy, aspect = model.vis.global_.fovy, options.width / options.height
        center, half = frame_region(replay.traj, replay.task, margin=FRAME_PAD)
        center, half = fit_region(center, half, framed_points(replay), fovy_deg=fovy, aspect=aspect, band=band)
        return top_down_camera(center, half, fovy_deg=fovy, aspect=aspect)
    if options.camera == "free":
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        xy = np.column_stack([replay.traj.x, replay.traj.y])
        low, high = xy.min(axis=0), xy.max(axis=0)
        center = (low + high) / 2.0 if options.lookat is None else np.asarray(options.lookat, dtype=float)
        half = max(0.5, float(np.max(high - low)) / 2.0 + 0.4)
        fovy = math.radians(model.vis.global_.fovy)
        cam.lookat[:] = [center[0], center[1], 0.0]
        cam.distance = options.distance if options.distance is not None else 1.5 * half / math.tan(fovy / 2.0)
        cam.azimuth, cam.elevation = options.azimuth, options.elevation
        return cam
    name = {"tracking": f"{replay.robot.prefix}tracking", "arena": "top_down"}[options.camera]
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name) < 0:
        cameras = [model.camera(i).name for i in range(model.ncam)]
        raise RenderError(f"camera {options.camera!r}: the world has no camera {name!r} (cameras: {', '.join(cameras)})")
    return name


# ----- overlays: user geoms in the scene -------------------------------------------------------
def _new_geom(scene: mujoco.MjvScene, kind: int, rgba: Sequence[float]) -> mujoco.MjvGeom | None:
    if scene.ngeom >= scene.maxgeom:
        warnings.warn("the scene is full: some overlay geoms are not drawn", RuntimeWarning, stacklevel=3)
        return None
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(geom, kind, np.zeros(3), np.zeros(3), np.eye(3).ravel(), np.asarray(rgba, dtype=np.float32))
    scene.ngeom += 1
    return geom


def add_polyline(scene: mujoco.MjvScene, xy: np.ndarray, rgba: Sequence[float], *, width_px: float) -> None:
    """Line segments through the (n, 2) points ``xy`` [m], just above the floor."""
    for a, b in zip(xy[:-1], xy[1:]):
        geom = _new_geom(scene, mujoco.mjtGeom.mjGEOM_LINE, rgba)
        if geom is None:
            return
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_LINE, width_px,
                             np.array([a[0], a[1], OVERLAY_Z]), np.array([b[0], b[1], OVERLAY_Z]))


def add_arrow(scene: mujoco.MjvScene, arrow: Arrow, *, z: float = 0.03, width: float | None = None) -> None:
    """An arrow geom from the pose along its heading, ``z`` [m] above the floor (a little, by default),
    its shaft ``width`` [m] thick (default a tenth of its length). MuJoCo draws the arrow geom of a
    connector of length L only about L/2 long (:data:`MJ_ARROW_DRAWN`)."""
    geom = _new_geom(scene, mujoco.mjtGeom.mjGEOM_ARROW, arrow.rgba)
    if geom is None:
        return
    x, y, _ = arrow.pose
    tx, ty = arrow.tip()
    mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, 0.1 * arrow.length if width is None else width,
                         np.array([x, y, z]), np.array([tx, ty, z]))


def add_shape(scene: mujoco.MjvScene, shape: Shape, *, width_px: float) -> None:
    if isinstance(shape, Arrow):
        add_arrow(scene, shape)
    elif isinstance(shape, (Polyline, Arc)):
        add_polyline(scene, shape.xy(), shape.rgba, width_px=width_px)
    else:
        raise TypeError(f"unknown overlay shape {shape!r}")


# ----- text ------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=8)
def _font(size: int) -> Any:
    from PIL import ImageFont

    return ImageFont.load_default(size=size)


def draw_text(frame: np.ndarray, lines: Sequence[str]) -> np.ndarray:
    """``lines`` in white on a dark box in the frame's top-left corner; font scales with height."""
    from PIL import Image, ImageDraw

    height = frame.shape[0]
    size = max(8, round(height / 30))
    pad = max(2, size // 3)
    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image, "RGBA")
    text = "\n".join(lines)
    left, top, right, bottom = draw.multiline_textbbox((2 * pad, 2 * pad), text, font=_font(size))
    draw.rectangle((pad, pad, right + pad, bottom + pad), fill=(0, 0, 0, 150))
    draw.multiline_text((2 * pad, 2 * pad), text, font=_font(size), fill=(255, 255, 255, 255))
    return np.asarray(image)


def case_caption(scenario: Scenario, case: dict[str, Any], *, index: int = 0,
                 result: dict[str, Any] | None = None) -> str:
    """The caption of case ``index`` (its result JSON entry ``case``): what that case did, and only that.

    Its label (the goalkeeper's shot), its first metric scored per case (the first it failed, if
    any) with its value and bound,
    and its verdict from ``wmrsim.verdicts`` (FAIL, DIVERGED, pass, or the task's outcome such as
    ``GOAL (unreachable)``, which is never called a pass). A scenario scored on an aggregate over
    its cases (``reachable_save_rate``) has no per-case bound: with the run's ``result`` JSON the
    aggregate comes on a line of its own, marked ``scenario``, with its own PASS or FAIL.
    """
    from wmrsim import verdicts

    task = make_task(scenario, index)
    metrics = case["metrics"]
    outcome = task.outcome(metrics)
    verdict = verdicts.case_verdict(case, scenario.score, outcome)
    said = outcome if outcome and verdict == verdicts.outcome_word(outcome) else (
        f"{verdict}, {outcome}" if outcome else verdict)
    labels = verdicts.case_labels(scenario)
    prefix = f"{labels[0]} {labels[1][index]}: " if labels and index < len(labels[1]) else ""
    per_case = verdicts.per_case_bounds(scenario.score)

    def shown(name: str) -> str:
        value = metrics.get(name)
        unit = METRICS.get(name).unit
        return "never" if value is None else f"{value:.4g} {'' if unit == '-' else unit}".rstrip()

    if per_case:  # the first bound the case failed, else the first one
        name = next((m for m in case.get("failed", []) if m in per_case), per_case[0])
        line = f"{prefix}{name} {shown(name)} ({verdicts.bound_text(scenario.score[name])}): {said}"
    elif outcome or verdict == verdicts.DIVERGED:
        line = f"{prefix}{said}"
    else:
        name = next((m for m in task.metrics if verdicts.scored_per_case(m)), task.metrics[0])
        line = f"{prefix}{name} {shown(name)} (not scored per case)"
    lines = [line]
    if result is not None:
        lines += [f"scenario: {a.text()}" for a in verdicts.aggregate_lines(result, scenario.score) if a.scored]
    return "\n".join(lines)


# ----- GL --------------------------------------------------------------------------------------
def current_backend() -> str:
    return os.environ.get("MUJOCO_GL", "").strip().lower() or "glfw"


def open_renderer(model: mujoco.MjModel, *, width: int, height: int, max_geom: int = 10000) -> mujoco.Renderer:
    """A ``mujoco.Renderer`` (use it as a context manager). Raises :class:`BackendUnavailable`."""
    offwidth, offheight = model.vis.global_.offwidth, model.vis.global_.offheight
    if width > offwidth or height > offheight:
        raise RenderError(f"resolution {width}x{height} is larger than the offscreen buffer {offwidth}x{offheight} "
                          "of models/arena.xml (<visual><global offwidth=.. offheight=..>)")
    try:
        return mujoco.Renderer(model, height=height, width=width, max_geom=max_geom)
    except Exception as exc:  # the GL layers raise ImportError, RuntimeError, GLError, AttributeError...
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise BackendUnavailable(current_backend(), reason) from None


def probe_backend(backend: str, *, timeout: float = 120.0) -> str | None:
    """None if a child process can open an offscreen context with ``backend``, else why not."""
    env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    code = "import mujoco; c = mujoco.GLContext(16, 16); c.make_current(); c.free()"
    try:
        proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return f"no context within {timeout:g} s"
    if proc.returncode == 0:
        return None
    lines = [line for line in proc.stderr.strip().splitlines() if line.strip()]
    return lines[-1] if lines else f"exit code {proc.returncode}"


def fallback_backend(failed: BackendUnavailable, *, probe: Callable[[str], str | None] = probe_backend) -> str:
    """The first other backend (EGL, then OSMesa) that works; RenderError with the install hint if none."""
    reasons = [f"{failed.backend}: {failed.reason}"]
    for backend in GL_BACKENDS:
        if backend == failed.backend:
            continue
        reason = probe(backend)
        if reason is None:
            return backend
        reasons.append(f"{backend}: {reason}")
    raise RenderError(f"no GL backend works ({'; '.join(reasons)}). {INSTALL_HINT}")


def render_or_fallback(render_here: Callable[[], RenderInfo], child_argv: Callable[[], list[str]]) -> RenderInfo | None:
    """``render_here()``; if this process's GL fails, ``wmrsim <child_argv()>`` under a backend that works.

    Prints a one-line notice on stderr before falling back. Returns None after a fallback (the
    child wrote the file). ``child_argv`` is only called on a fallback (it may write a replay dir).
    """
    try:
        return render_here()
    except BackendUnavailable as exc:
        if os.environ.get(_CHILD_ENV):
            raise RenderError(f"{exc}. {INSTALL_HINT}") from None
        backend = fallback_backend(exc)
        print(f"wmrsim: {exc.backend} rendering is not available ({exc.reason}); falling back to {backend}",
              file=sys.stderr)
        env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend, **{_CHILD_ENV: "1"})
        code = "import sys; from wmrsim.cli import main; sys.exit(main(sys.argv[1:]))"
        proc = subprocess.run([sys.executable, "-c", code, *child_argv()], env=env)
        if proc.returncode != 0:
            raise RenderError(f"rendering with {backend} failed (exit code {proc.returncode})") from None
        return None


# ----- frames and files ------------------------------------------------------------------------
def render_frames(
    scenario: Scenario,
    traj: Trajectory,
    *,
    start: Pose,
    options: VideoOptions = VideoOptions(),
    title: str = "",
    caption: str | None = None,
    case: int = 0,
) -> Iterator[np.ndarray]:
    """Frames (height, width, 3) uint8 of one case, one per :func:`frame_samples` index.

    ``title`` and ``caption`` are the first and the last line(s) of the text block (with the time
    and the main error signal between them); a caption may hold several lines (:func:`case_caption`).
    """
    replay = Replay(scenario, traj, start, case)
    samples = frame_samples(traj.t, options.fps)
    signal = next(iter(error_signals(traj, replay.task)), None) if options.text else None
    # the text block's lines, as below (the time line's width does not matter, only the count)
    text_lines = [*([title] if title else []), "t = 0.00 s", *(caption.splitlines() if caption else [])]
    camera = _camera(replay, options, band=text_band(text_lines, options.height) if options.text else 0.0)
    trail = trail_samples(traj)
    width_px = max(1.0, options.height / 200.0)
    max_geom = replay.model.ngeom + len(trail) + 10000
    apply_quality(replay.model, options)
    scene_option = mujoco.MjvOption()
    scene_option.geomgroup[MARKER_GROUP] = 0  # the markers are drawn as overlays instead
    outline = robot_outline(replay) if options.heading else None
    with open_renderer(replay.model, width=options.width, height=options.height, max_geom=max_geom) as renderer:
        for i in samples:
            replay.show(int(i))
            renderer.update_scene(replay.data, camera=camera, scene_option=scene_option)
            scene = renderer.scene
            for shape in [*replay.task.overlays(float(traj.t[i])), *replay.task.run_overlays(traj, int(i))]:
                add_shape(scene, shape, width_px=width_px)
            if options.trail and i > 0:
                past = trail[: np.searchsorted(trail, i)]
                add_polyline(scene, np.column_stack([traj.x[[*past, i]], traj.y[[*past, i]]]), TRAIL_RGBA,
                             width_px=width_px)
            if outline is not None:
                arrow, z = heading_arrow(replay.robot.pose(replay.data), outline)  # the pose drawn
                add_arrow(scene, arrow, z=z, width=0.05 * arrow.length)
            frame = renderer.render()
            if options.text:
                lines = [title] if title else []
                lines.append(f"t = {traj.t[i]:6.2f} s")
                if signal is not None:
                    lines[-1] += f"   {signal.name} {signal.values[i]:.4f} {signal.unit}"
                if caption:
                    lines.append(caption)
                frame = draw_text(frame, lines)
            yield frame


def _writer(path: Path, fps: float) -> Any:
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise RenderError(f"video {str(path)!r}: expected a file name ending in {' or '.join(VIDEO_SUFFIXES)}")
    import imageio.v2 as imageio

    if suffix == ".gif":
        return imageio.get_writer(path, mode="I", duration=1000.0 / fps, loop=0)
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise RenderError("MP4 video needs imageio-ffmpeg: pip install 'wmrsim[video]' (or write a .gif)") from None
    return imageio.get_writer(path, format="FFMPEG", fps=fps, codec="libx264", pixelformat="yuv420p",
                              macro_block_size=2, quality=8, ffmpeg_log_level="error")


class _ProgressLines:
    """A render's progress off a terminal (a log, a pipe): ``render: out.mp4 120/331 frames, 5 s``
    to stderr every ``every`` seconds and at the end, where a bar would only write carriage returns."""

    def __init__(self, total: int, label: str, every: float = 5.0) -> None:
        self.total, self.label, self.every, self.done = total, label, every, 0
        self.began = self.last = time.perf_counter()

    def update(self, n: int = 1) -> None:
        self.done += n
        now = time.perf_counter()
        if self.done == self.total or now - self.last >= self.every:
            self.last = now
            print(f"render: {self.label} {self.done}/{self.total} frames, {now - self.began:.0f} s", file=sys.stderr,
                  flush=True)

    def close(self) -> None:
        pass


def _progress(total: int, show: bool | None, label: str) -> Any:
    """A tqdm bar on a terminal, progress lines off one; None for short renders or ``show`` False."""
    if show is False or (show is None and total < LONG_RENDER_FRAMES):
        return None
    if show is None and not sys.stderr.isatty():
        return _ProgressLines(total, label)
    try:
        from tqdm import tqdm
    except ImportError:
        if show:
            raise RenderError("the progress bar needs tqdm: pip install 'wmrsim[video]'") from None
        return _ProgressLines(total, label)
    return tqdm(total=total, unit="frame", desc=label, disable=False, leave=False)


def render_case(
    scenario: Scenario,
    traj: Trajectory,
    path: str | Path,
    *,
    start: Pose,
    options: VideoOptions = VideoOptions(),
    title: str = "",
    caption: str | None = None,
    case: int = 0,
) -> RenderInfo:
    """Render one recorded case to ``path`` (.mp4 or .gif); see :func:`render_frames`."""
    path = Path(path)
    if path.suffix.lower() == ".mp4" and (options.width % 2 or options.height % 2):
        raise RenderError(f"resolution {options.width}x{options.height}: MP4 (yuv420p) needs an even width and height")
    n_frames = len(frame_samples(traj.t, options.fps))
    began = time.perf_counter()
    frames = render_frames(scenario, traj, start=start, options=options, title=title, caption=caption, case=case)
    first = next(frames)  # opens GL before any file is created
    path.parent.mkdir(parents=True, exist_ok=True)
    from wmrsim.io import atomic_path

    bar = _progress(n_frames, options.progress, path.name)
    count = 0
    with atomic_path(path) as temp:  # a reader never sees half a video
        writer = _writer(temp, options.fps)
        try:
            for frame in itertools.chain([first], frames):
                writer.append_data(frame)
                count += 1
                if bar is not None:
                    bar.update()
        finally:
            writer.close()
            frames.close()
            if bar is not None:
                bar.close()
    return RenderInfo(path, count, options.width, options.height, options.fps, time.perf_counter() - began)

