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
    blend = lambda rgba: tuple(0.45 * np.array(rgba[:3]) + 0.55) + (1.0,)  # noqa: E731  (alpha 0.45 on white)
    assert _has_colour(image, blend(ARC_RGBA)) and _has_colour(image, blend(REFERENCE_RGBA))
    assert not _has_colour(image, GOAL_RGBA), "the hook replaced the goal arrow"


def _axes_region(image: np.ndarray) -> np.ndarray:
    """The plot area only: the legend sits outside the axes on the right (x > ~70 % of the width)."""
    return image[:, : int(0.7 * image.shape[1])]


def test_kinematic_plant_path_shows_where_it_lies_under_the_mujoco_path(written, short_run):
    """The two paths of the short run nearly coincide (kinematic_deviation of mm); the kinematic
    plant is drawn as a wider light band beneath, so its colour shows beside the MuJoCo path."""
    from matplotlib import colormaps

    scenario, result = short_run
    assert result.cases[0].metrics["kinematic_deviation"] < 0.01  # they do lie on top of each other
    image = _axes_region(iio.imread(written[0] / "xy.png"))
    band = plots._lighten(colormaps["tab10"](0), plots.KINEMATIC_LIGHTEN)
    assert _has_colour(image, band, tol=6, at_least=300), "the kinematic plant's path is hidden"
    assert _has_colour(image, colormaps["tab10"](0), at_least=100), "the MuJoCo path is hidden"


def test_cases_with_the_same_path_can_be_told_apart(short_run, tmp_path):
    """Two cases with identical paths: the later one must not hide the earlier one."""
    from matplotlib import colormaps

    scenario, result = short_run
    traj = result.cases[0].trajectory
    start = scenario.starts[0]
    plots.plot_xy(scenario, [(0, start, traj, None), (1, start, traj, None)], tmp_path / "xy.png")
    image = _axes_region(iio.imread(tmp_path / "xy.png"))
    for i in (0, 1):
        assert _has_colour(image, colormaps["tab10"](i), tol=8, at_least=15), f"case {i} cannot be seen"
    assert plots.MARKERS[0] != plots.MARKERS[1]


def test_many_shots_get_one_panel_each_with_the_ball_in_the_legend(tmp_path, monkeypatch):
    """goalkeeper_shots (16 shots): small multiples on shared axes around the goal, one panel per
    shot titled with its verdict, the ball's path drawn and named in the legend; a rebound far
    away does not stretch the axes."""
    import wmrsim
    from wmrsim.runner import run

    scenario = wmrsim.load_scenario("goalkeeper_shots", overrides=["duration=1.5", "task.transient=0.0"])
    result = run(scenario)
    figures = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: figures.append(fig) or path)
    plots.write_plots(scenario, [c.trajectory for c in result.cases], tmp_path, cases=result.to_dict()["cases"])
    fig = figures[0]  # xy.png
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == len(scenario.starts) == 16
    assert all(("SAVED" in ax.get_title()) or ("GOAL" in ax.get_title()) or ax.get_title().startswith("case")
               for ax in panels)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("ball" in text for text in legend) and "goal mouth" in legend
    x0, x1 = panels[0].get_xlim()
    y0, y1 = panels[0].get_ylim()
    assert x1 - x0 < 6.0 and y1 - y0 < 7.0  # around the goal, not the whole field
