"""Rendering cost per frame (frames/s) at 640x480 through the GL backend of MUJOCO_GL (EGL default).

Replays a short recorded parking run and times, per camera:
  gl        mujoco only: set qpos + mj_forward + update_scene + render (the GL floor), at the
            model's quality (4096 shadow map, 4x multisampling: MuJoCo's defaults);
  gl_low    the same as rendered with VideoOptions(fast=True) / --fast: a 1024 shadow map and no
            multisampling, to show what those cost on a CPU;
  frames    wmrsim.render.render_frames: the above plus overlays (trail, goal arrow) and the text;
  mp4       wmrsim.render.render_case: frames plus H.264 encoding to a file (needs wmrsim[video]);
  mp4_fast  the same with --fast.

    python scripts/render_throughput.py                     # prints a table, writes the JSON below
    python scripts/render_throughput.py --frames 60 --size 640x480 --json benchmarks/render_throughput_cpu.json

The JSON records the GL vendor/renderer strings (e.g. llvmpipe for CPU EGL), the CPU count and
the load average, since the figure depends on all of them.
"""

from __future__ import annotations

import argparse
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


def _gl_only(replay: render.Replay, samples: np.ndarray, camera: str, width: int, height: int, *,
             shadowsize: int | None = None, offsamples: int | None = None) -> float:
    model = replay.model
    saved = model.vis.quality.shadowsize, model.vis.quality.offsamples
    if shadowsize is not None:
        model.vis.quality.shadowsize, model.vis.quality.offsamples = shadowsize, offsamples
    try:
        return _time_frames(replay, samples, camera, width, height)
    finally:
        model.vis.quality.shadowsize, model.vis.quality.offsamples = saved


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
        gl = _gl_only(replay, samples, gl_camera, width, height)
        gl_low = _gl_only(replay, samples, gl_camera, width, height, shadowsize=render.FAST_SHADOWSIZE, offsamples=0)
        began = time.perf_counter()
        n = sum(1 for _ in render.render_frames(scenario, traj, start=start, options=options, title="throughput"))
        frames = n / (time.perf_counter() - began)
        with tempfile.TemporaryDirectory() as tmp:
            done = render.render_case(scenario, traj, Path(tmp) / "t.mp4", start=start, options=options)
        mp4 = done.frames / done.seconds
        with tempfile.TemporaryDirectory() as tmp:
            done = render.render_case(scenario, traj, Path(tmp) / "t.mp4", start=start,
                                      options=replace(options, fast=True))
        mp4_fast = done.frames / done.seconds
        info["frames_per_second"][camera] = {"gl": round(gl, 2), "gl_low": round(gl_low, 2),
                                             "frames": round(frames, 2), "mp4": round(mp4, 2),
                                             "mp4_fast": round(mp4_fast, 2)}
        print(f"{camera:>9}: gl {gl:6.2f} frames/s ({1000 / gl:5.0f} ms/frame), gl_low {gl_low:6.2f}, "
              f"with overlays+text {frames:6.2f}, to MP4 {mp4:6.2f} (--fast: {mp4_fast:6.2f}) frames/s")
    print(f"GL: {info['gl']['renderer']} ({info['gl']['vendor']}), MUJOCO_GL={info['mujoco_gl']}, "
          f"{info['cpu_count']} CPUs, load {info['load_average_1min']:.2f}")
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(info, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
