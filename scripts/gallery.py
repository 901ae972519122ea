"""The gallery: a short looping GIF and a PNG still per headline scenario, from wmrsim's own renders.

Each GIF is the case's top-down video as ``wmrsim run NAME --case K --video out.mp4`` renders it
(``wmrsim.render.render_frames``: the recorded states replayed offscreen, with the trail, the
heading arrow, the task's shapes and the text block), at a small size and a few frames a second,
played faster than real time for long runs, and holding the last frame; the PNG is the last
frame, with the whole trail. The goalkeeper's case is picked from the run's result (``best_save``).

    python scripts/gallery.py                       # docs/images/gallery/*.gif, *.png (docs/gallery.md)
    python scripts/gallery.py --out /tmp/g --only parking --size 320x200
    python scripts/gallery.py --out /tmp/g --still  # the PNG stills alone

MUJOCO_GL=egl (the default) renders on the CPU through Mesa where there is no GPU: about 0.3-1 s a
frame at 640x400, so the whole gallery takes a few minutes.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import wmrsim  # first: it sets MUJOCO_GL=egl before mujoco picks its GL backend

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "docs" / "images" / "gallery"
#: frames per second the GIF plays at, and the longest it plays [s] (a longer run plays faster)
GIF_FPS = 10.0
MAX_PLAY_S = 6.0
#: how long the last frame is held [s], so the outcome can be read before the loop restarts
HOLD_S = 2.0
#: colours in the GIF's one shared palette (one palette for every frame: no flicker, small deltas),
#: of which ACCENTS are kept for the vivid pixels (robot, trail, goal, ball), so that a few pixels
#: of green are not merged into the grey floor
COLOURS = 192
ACCENTS = 48


@dataclass(frozen=True)
class Entry:
    """One picture: case ``case`` of the bundled scenario ``name`` (None: picked by ``pick`` from the
    run's ``wmrsim.Result``), written to ``<out>/<stem>.gif`` and ``<out>/<stem>.png`` (the still);
    ``caption`` says what it shows (docs/gallery.md repeats it)."""

    stem: str
    name: str
    caption: str
    case: int | None = 0
    pick: Callable[[Any], int] | None = None


def best_save(result: Any) -> int:
    """Of the goalkeeper shots saved (``saved`` = 1), the one where the keeper ran farthest for the
    size of the scene: its path length over the larger side of the ball path's bounding box (a save
    that needed a run, and a picture that is not mostly a long rebound). ValueError if none was saved."""
    import numpy as np

    scores = []
    for i, case in enumerate(result.cases):
        if case.metrics.get("saved") != 1.0 or case.trajectory is None:
            continue
        extra = case.trajectory.extra
        span = max(float(np.ptp(extra["ball_x"])), float(np.ptp(extra["ball_y"])), 1e-9)
        scores.append(((case.metrics.get("path_length") or 0.0) / span, -i))
    if not scores:
        raise ValueError(f"{result.scenario}: no shot was saved, so there is no save to show")
    return -max(scores)[1]


ENTRIES: tuple[Entry, ...] = (
    Entry("parking", "parking", "The differential drive parks on the goal pose with the polar-coordinate law, "
          "from a start across from it and facing away.", case=2),
    Entry("car_parking", "car_parking", "The car-like robot parallel-parks between two parked cars: forward past "
          "the slot, a cusp, then two reversing arcs in.", case=0),
    Entry("car_lap", "car_lap_stanley", "The car laps a rounded rectangle at 1.5 m/s with the Stanley steering "
          "law, from a start 0.3 m off the path.", case=0),
    Entry("goalkeeper_save", "goalkeeper_shots", "The goalkeeper law holds the robot on its arc in front of the "
          "goal, and it blocks a rolling ball (a saved shot, picked from the run's result).", case=None,
          pick=best_save),
    Entry("skid_turn", "skid_turn_in_place", "The skid-steer turns in place, a half turn left and a quarter turn "
          "back, open loop through its ICR kinematic model.", case=0),
)


def command(entry: Entry, case: int) -> str:
    """The command that renders the same case as a video."""
    return f"wmrsim run {entry.name}" + (f" --case {case}" if case else "") + " --video out.mp4"


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected WIDTHxHEIGHT, e.g. 640x400") from None
    if width < 16 or height < 16:
        raise argparse.ArgumentTypeError(f"{text!r}: expected at least 16x16 pixels")
    return width, height


def write_gif(frames: Sequence[Any], path: Path, *, fps: float, hold_s: float = HOLD_S,
              colours: int = COLOURS) -> None:
    """``frames`` (RGB uint8 arrays) as a looping GIF at ``fps``, the last one held ``hold_s`` [s].

    One palette of ``colours`` for all frames (``ACCENTS`` of them for the vivid pixels), without dithering,
    so the floor does not shimmer; in each later frame the pixels that did not change are one
    reserved transparent index over the frame before (disposal 1), which LZW packs into almost
    nothing: a 640x400 run of 50 frames takes about 100 kB instead of 400."""
    import numpy as np
    from PIL import Image

    arrays = [np.asarray(frame, dtype=np.uint8) for frame in frames]
    if not 2 * ACCENTS <= colours <= 255:
        raise ValueError(f"colours {colours}: expected {2 * ACCENTS} to 255 (a GIF holds 256 with the transparent one)")
    sampled = [*arrays[:: max(1, len(arrays) // 8)], arrays[-1]]
    pixels = np.concatenate([a.reshape(-1, 3) for a in sampled])
    vivid = pixels[pixels.max(axis=1).astype(int) - pixels.min(axis=1) > 40]  # the robot, the overlays, the ball
    rgb = [level for grey in range(0, 256, 17) for level in (grey, grey, grey)]  # 16 greys: tyres, text, shadows
    for group, n in ((pixels, colours - ACCENTS - 16), (vivid, ACCENTS)):
        if len(group):
            rgb += Image.fromarray(group[None]).quantize(colors=n, method=Image.Quantize.MEDIANCUT).getpalette()
    clear = len(rgb) // 3  # the reserved index, after the real colours
    if clear > 255:
        raise ValueError(f"colours {colours}: the palette came out with {clear} colours, more than a GIF's 255 + 1")
    palette = Image.new("P", (1, 1))
    palette.putpalette(rgb)
    rgb = rgb + [255, 0, 255]
    indices = [np.asarray(Image.fromarray(a).quantize(palette=palette, dither=Image.Dither.NONE)) for a in arrays]
    images = []
    for k, index in enumerate(indices):
        index = index.astype(np.uint8)
        if k:
            index = np.where(index == indices[k - 1], clear, index).astype(np.uint8)
        image = Image.fromarray(index, mode="P")
        image.putpalette(rgb)
        images.append(image)
    step = round(1000.0 / fps)
    durations = [step] * (len(images) - 1) + [max(step, round(1000.0 * hold_s))]
    path.parent.mkdir(parents=True, exist_ok=True)
    temp = path.with_name(path.name + ".part")
    images[0].save(temp, format="GIF", save_all=True, append_images=images[1:], duration=durations, loop=0,
                   disposal=1, transparency=clear, optimize=False, palette=bytes(rgb))  # one table for all frames
    temp.replace(path)


def render_entry(entry: Entry, out: Path, *, size: tuple[int, int], still_only: bool = False,
                 gif_fps: float = GIF_FPS, max_play_s: float = MAX_PLAY_S) -> dict[str, Any]:
    """Run ``entry``'s scenario and render its case: the GIF (unless ``still_only``) and the PNG still
    of the last frame, with the whole trail. Returns what was written, for the listing."""
    from PIL import Image

    from wmrsim import render

    scenario = wmrsim.load_scenario(entry.name)
    result = wmrsim.run(scenario)
    data = result.to_dict()
    case = entry.case if entry.pick is None else entry.pick(result)
    traj = result.cases[case].trajectory
    duration = float(traj.t[-1] - traj.t[0])
    title = f"{scenario.name}  case {case}"
    caption = render.case_caption(scenario, data["cases"][case], index=case, result=data)

    def frames(fps: float, title: str) -> list[Any]:
        options = render.VideoOptions(width=size[0], height=size[1], fps=fps, progress=False)
        return list(render.render_frames(scenario, traj, start=scenario.starts[case], options=options, case=case,
                                         title=title, caption=caption))

    written: list[Path] = []
    speed = max(1.0, duration / max_play_s)  # > 1: the GIF plays faster than real time
    n_frames = 0
    if not still_only:
        video = frames(gif_fps / speed, title + (f"  ({speed:.3g}x speed)" if speed > 1.0 else ""))
        n_frames = len(video)
        write_gif(video, out / f"{entry.stem}.gif", fps=gif_fps)
        written.append(out / f"{entry.stem}.gif")
    last = frames(1.0 / max(duration, 1e-6), title)[-1]  # two frames: the first and the last state
    still = out / f"{entry.stem}.png"
    temp = still.with_name(still.name + ".part")
    Image.fromarray(last).save(temp, format="PNG", optimize=True)
    temp.replace(still)
    written.append(still)
    return {"paths": written, "case": case, "frames": n_frames, "speed": speed,
            "bytes": sum(path.stat().st_size for path in written), "command": command(entry, case)}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     epilog="The pictures and their captions: docs/gallery.md.")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"folder to write into (default {DEFAULT_OUT})")
    parser.add_argument("--size", type=_size, default=(640, 400), help="WIDTHxHEIGHT of each picture (default 640x400)")
    parser.add_argument("--only", action="append", choices=[e.name for e in ENTRIES], metavar="NAME",
                        help="render only this scenario (repeatable; default all: "
                             f"{', '.join(e.name for e in ENTRIES)})")
    parser.add_argument("--still", action="store_true", help="write only the PNG stills (no GIFs; much quicker)")
    args = parser.parse_args(argv)
    from wmrsim.render import INSTALL_HINT, BackendUnavailable, RenderError

    if args.out.exists() and not args.out.is_dir():
        print(f"gallery: --out {args.out}: exists and is not a folder", file=sys.stderr)
        return 2
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"gallery: --out {args.out}: the folder cannot be made ({exc.strerror or exc})", file=sys.stderr)
        return 2
    total = 0
    for entry in ENTRIES:
        if args.only and entry.name not in args.only:
            continue
        try:
            done = render_entry(entry, args.out, size=args.size, still_only=args.still)
        except BackendUnavailable as exc:
            print(f"gallery: {entry.name}: {exc}. {INSTALL_HINT}", file=sys.stderr)
            return 2
        except (RenderError, ValueError) as exc:
            print(f"gallery: {entry.name}: {exc}", file=sys.stderr)
            return 2
        total += done["bytes"]
        what = "" if args.still else f", {done['frames']} frames" + (
            f" at {done['speed']:.3g}x speed" if done["speed"] > 1.0 else "")
        for path in done["paths"]:
            print(f"wrote {path} ({math.ceil(path.stat().st_size / 1024)} kB)")
        print(f"  {entry.name} case {done['case']}{what}: {done['command']}", flush=True)
    print(f"{math.ceil(total / 1024)} kB in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
