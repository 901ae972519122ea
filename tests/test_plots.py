"""PNG plots: the four files exist at 800x600, are not blank, and show what they claim to show
(the case's colour for its path, the goal's colour for the goal), without golden images."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest

pytest.importorskip("matplotlib")

from wmrsim import plots  # noqa: E402
from wmrsim.overlays import GOAL_RGBA  # noqa: E402


def _has_colour(image: np.ndarray, rgba, *, tol: int = 12, at_least: int = 20) -> bool:
    target = np.array(rgba[:3]) * 255
    close = np.all(np.abs(image[..., :3].astype(float) - target) <= tol, axis=-1)
    return int(close.sum()) >= at_least


@pytest.fixture(scope="module")
def written(short_run, tmp_path_factory):
    scenario, result = short_run
    directory = tmp_path_factory.mktemp("plots")
    paths = plots.write_plots(scenario, [c.trajectory for c in result.cases], directory,
                              cases=result.to_dict()["cases"])
    return directory, paths


def test_all_plots_are_written_at_800x600_and_not_blank(written):
    directory, paths = written
    assert [p.name for p in paths] == list(plots.PLOT_FILES)
    for path in paths:
        image = iio.imread(path)
        assert image.shape[:2] == (600, 800), path.name
        assert image[..., :3].std() > 10.0, f"{path.name} is blank"
        assert len(np.unique(image[..., :3].reshape(-1, 3), axis=0)) > 50, path.name


def test_xy_plot_draws_the_case_path_and_the_goal(written):
    from matplotlib import colormaps

    image = iio.imread(written[0] / "xy.png")
    assert _has_colour(image, colormaps["tab10"](0)), "case 0's path is missing"
    assert _has_colour(image, GOAL_RGBA), "the goal is missing"


def test_torque_plot_draws_the_limits_and_velocity_plot_both_signals(written, short_run):
    from matplotlib import colormaps

    for name in ("torques.png", "velocities.png", "errors.png"):
        assert _has_colour(iio.imread(written[0] / name), colormaps["tab10"](0)), name
    assert _has_colour(iio.imread(written[0] / "torques.png"), (0, 0, 0, 1), tol=30, at_least=500)  # dashed limits


def test_nothing_recorded_is_refused(short_run, tmp_path):
    scenario, _ = short_run
    with pytest.raises(plots.PlotError, match="no case has a recorded trajectory"):
        plots.write_plots(scenario, [None], tmp_path)


def test_task_shapes_from_the_overlays_hook_are_drawn(short_run, tmp_path, monkeypatch):
    """A task's Arc (the goalkeeper's) and Polyline (a reference) appear on the XY plot."""
    from wmrsim.overlays import ARC_RGBA, REFERENCE_RGBA, Arc, Polyline
    from wmrsim.tasks.pose import PoseTask

    shapes = [Arc(center=(0.0, 0.0), radius=0.5, start=-1.5, end=1.5),
              Polyline(np.array([[-0.5, -0.5], [0.8, -0.5], [0.8, 0.6]]))]
    monkeypatch.setattr(PoseTask, "overlays", lambda self, t: shapes)
    scenario, result = short_run
    plots.write_plots(scenario, [result.cases[0].trajectory], tmp_path)
    image = iio.imread(tmp_path / "xy.png")
    blend = lambda rgba: tuple(0.6 * np.array(rgba[:3]) + 0.4) + (1.0,)  # noqa: E731  (alpha 0.6 on white)
    assert _has_colour(image, blend(ARC_RGBA)) and _has_colour(image, blend(REFERENCE_RGBA))
    assert not _has_colour(image, GOAL_RGBA), "the hook replaced the goal arrow"
