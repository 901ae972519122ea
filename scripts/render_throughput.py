"""Rendering cost per frame (frames/s) at 640x480 through the GL backend of MUJOCO_GL (EGL default).

Replays a short recorded parking run and times, per camera and per quality (render.VideoOptions:
``full`` is MuJoCo's own, a 4096 shadow map, 4x multisampling and the floor's reflection pass; the
default is a 1024 shadow map and no reflection, 4x multisampling kept; ``fast`` drops the
multisampling too):
  gl_full, gl, gl_fast   mujoco only: set qpos + mj_forward + update_scene + render (the GL floor);
  frames, frames_full    wmrsim.render.render_frames: the above plus overlays (trail, arrows) and text;
  mp4, mp4_fast, mp4_full  wmrsim.render.render_case: frames plus H.264 encoding (needs wmrsim[video]).
``--compare PNG`` also writes one frame of each quality side by side (the docs' picture), with the
mean absolute difference of each from ``full`` [grey levels].

    python scripts/render_throughput.py                     # prints a table, writes the JSON below
    python scripts/render_throughput.py --frames 60 --size 640x480 --json benchmarks/render_throughput_cpu.json \
        --compare docs/images/render_quality.png

The JSON records the GL vendor/renderer strings (e.g. llvmpipe for CPU EGL), the CPU count and
the load average, since the figure depends on all of them.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import wmrsim  # first: it sets MUJOCO_GL=egl before mujoco picks its GL backend

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from wmrsim import render  # noqa: E402


def _gl_strings(model: mujoco.MjModel) -> dict[str, str]:
    with mujoco.Renderer(model, 16, 16):
        from OpenGL import GL

        return {key: GL.glGetString(name).decode() for key, name in
                (("vendor", GL.GL_VENDOR), ("renderer", GL.GL_RENDERER), ("version", GL.GL_VERSION))}


QUALITIES = {"full": {"full": True}, "default": {}, "fast": {"fast": True}}


@contextlib.contextmanager
def _quality(model: mujoco.MjModel, **options: bool):
    """The model rendered as ``VideoOptions(**options)`` renders it, restored afterwards."""
    saved = model.vis.quality.shadowsize, model.vis.quality.offsamples, model.mat_reflectance.copy()
    render.apply_quality(model, render.VideoOptions(**options))
    try:
        yield
    finally:
        model.vis.quality.shadowsize, model.vis.quality.offsamples = saved[:2]
        model.mat_reflectance[:] = saved[2]


def _gl_only(replay: render.Replay, samples: np.ndarray, camera: str, width: int, height: int, **options: bool) -> float:
    with _quality(replay.model, **options):
        return _time_frames(replay, samples, camera, width, height)


def _frame(replay: render.Replay, index: int, camera: str, width: int, height: int, **options: bool) -> np.ndarray:
    with _quality(replay.model, **options), mujoco.Renderer(replay.model, height, width) as renderer:
        replay.show(index)
        renderer.update_scene(replay.data, camera=camera)
        return renderer.render().copy()


def _time_frames(replay: render.Replay, samples: np.ndarray, camera: str, width: int, height: int) -> float:
    with mujoco.Renderer(replay.model, height, width) as renderer:
        replay.show(int(samples[0]))  # warm-up frame, not timed
        renderer.update_scene(replay.data, camera=camera)
        renderer.render()
        began = time.perf_counter()
        for i in samples:
            replay.show(int(i))
            renderer.update_scene(replay.data, camera=camera)
            renderer.render()
        return len(samples) / (time.perf_counter() - began)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=60, help="frames timed per camera and stage")
    parser.add_argument("--size", default="640x480", help="WIDTHxHEIGHT")
    parser.add_argument("--json", default="benchmarks/render_throughput_cpu.json", help="where to write the results")
    parser.add_argument("--compare", metavar="PNG", help="also write one frame of each quality side by side")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))

    scenario = wmrsim.load_scenario("parking", overrides=["duration=4", "start=[[1.0, 0.6, 1.0]]"])
    result = wmrsim.run(scenario)
    traj, start = result.cases[0].trajectory, scenario.starts[0]
    fps = args.frames / (traj.t[-1] - traj.t[0]) * (1 - 1e-9)  # so that the run gives args.frames + 1 frames
    samples = render.frame_samples(traj.t, fps)

    replay = render.Replay(scenario, traj, start)
    info = {
        "mujoco_gl": os.environ.get("MUJOCO_GL"),
        "gl": _gl_strings(replay.model),
        "size": f"{width}x{height}",
        "frames": len(samples),
        "cpu_count": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
        "machine": platform.machine(),
        "mujoco": mujoco.__version__,
        "frames_per_second": {},
    }
    for camera in ("top_down", "tracking"):
        gl_camera = f"{replay.robot.prefix}tracking" if camera == "tracking" else camera
        options = render.VideoOptions(camera=camera, width=width, height=height, fps=fps, progress=False)
        gl = {name: _gl_only(replay, samples, gl_camera, width, height, **q) for name, q in QUALITIES.items()}
        frames = {}
        for name in ("default", "full"):
            began = time.perf_counter()
            n = sum(1 for _ in render.render_frames(scenario, traj, start=start, options=replace(options, **QUALITIES[name]),
                                                    title="throughput"))
            frames[name] = n / (time.perf_counter() - began)
        mp4 = {}
        for name, q in QUALITIES.items():
            with tempfile.TemporaryDirectory() as tmp:
                done = render.render_case(scenario, traj, Path(tmp) / "t.mp4", start=start, options=replace(options, **q))
            mp4[name] = done.frames / done.seconds
        info["frames_per_second"][camera] = {
            "gl_full": round(gl["full"], 2), "gl": round(gl["default"], 2), "gl_fast": round(gl["fast"], 2),
            "frames": round(frames["default"], 2), "frames_full": round(frames["full"], 2),
            "mp4": round(mp4["default"], 2), "mp4_fast": round(mp4["fast"], 2), "mp4_full": round(mp4["full"], 2)}
        print(f"{camera:>9}: GL full {gl['full']:6.2f}, default {gl['default']:6.2f}, fast {gl['fast']:6.2f} frames/s; "
              f"with overlays+text {frames['default']:6.2f} (full {frames['full']:6.2f}); to MP4 {mp4['default']:6.2f} "
              f"(fast {mp4['fast']:6.2f}, full {mp4['full']:6.2f}); default/full {mp4['default'] / mp4['full']:.2f}x")
    if args.compare:
        camera = f"{replay.robot.prefix}tracking"
        shots = {name: _frame(replay, int(samples[len(samples) // 2]), camera, width, height, **q)
                 for name, q in QUALITIES.items()}
        info["difference_from_full"] = {name: round(float(np.abs(shot.astype(float) - shots["full"]).mean()), 4)
                                        for name, shot in shots.items()}
        pad = np.full((height, 8, 3), 255, np.uint8)
        picture = np.concatenate([shots["full"], pad, shots["default"], pad, shots["fast"]], axis=1)
        out = Path(args.compare)
        out.parent.mkdir(parents=True, exist_ok=True)
        import imageio.v3 as iio

        iio.imwrite(out, picture)
        print(f"wrote {out} (full | default | fast); mean |difference| from full: {info['difference_from_full']}")
    print(f"GL: {info['gl']['renderer']} ({info['gl']['vendor']}), MUJOCO_GL={info['mujoco_gl']}, "
          f"{info['cpu_count']} CPUs, load {info['load_average_1min']:.2f}")
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(info, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
