"""``wmrsim run --output --plots --report --video``, ``render``, ``plot``, ``report``: end to end
through the CLI (EGL on the CPU, 64x48), and bad input exits 2 with a message, no traceback."""

from __future__ import annotations

import imageio.v3 as iio
import pytest
import yaml

from wmrsim.cli import main
from conftest import SHORT_PARKING


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenario") / "short.yaml"
    path.write_text(yaml.safe_dump(dict(SHORT_PARKING, start=[[0.8, 0.4, 0.0], [-0.6, 0.3, 1.0]])))
    return path


def test_run_writes_replay_plots_video_and_report(scenario_file, tmp_path, capsys):
    pytest.importorskip("matplotlib")
    pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "out"
    code = main(["run", str(scenario_file), "--output", str(out), "--report", "--video", str(out / "case_1.mp4"),
                 "--case", "1", "--size", "64x48", "--fps", "5", "--no-progress"])
    assert code == 0
    for name in ("result.json", "scenario.yaml", "case_0.csv", "case_0.npz", "case_1.npz", "xy.png",
                 "errors.png", "velocities.png", "torques.png", "report.html", "case_1.mp4"):
        assert (out / name).is_file(), name
    assert len(iio.imread(out / "case_1.mp4", index=None, plugin="FFMPEG")) == 6
    page = (out / "report.html").read_text()
    assert 'src="case_1.mp4"' in page and 'src="xy.png"' in page

    # later, from the directory alone
    assert main(["render", str(out), "--video", str(tmp_path / "again.gif"), "--camera", "free",
                 "--size", "32x24", "--fps", "2"]) == 0
    assert len(iio.imread(tmp_path / "again.gif", index=None)) == 3
    assert main(["plot", str(out), "--plots", str(tmp_path / "plots")]) == 0
    assert (tmp_path / "plots" / "xy.png").is_file()
    assert main(["report", str(out), str(out), "--html", str(tmp_path / "both.html")]) == 0
    assert "2 of 2 scenarios passed" in (tmp_path / "both.html").read_text()


def test_a_gl_fallback_child_renders_with_the_same_options(tmp_path):
    """The ``wmrsim render`` argv of a fallback parses back to the very same VideoOptions."""
    from wmrsim import cli_media
    from wmrsim.cli import build_parser

    parser = build_parser()
    args = parser.parse_args(["run", "parking", "--video", "v.gif", "--case", "3", "--camera", "free", "--size",
                              "320x240", "--fps", "12.5", "--azimuth", "30", "--elevation", "-20", "--distance",
                              "2.5", "--lookat", "0.1,-0.2", "--no-trail", "--no-text", "--no-progress", "--fast"])
    child = parser.parse_args(cli_media._video_argv(args, tmp_path, tmp_path / "v.gif"))
    assert child.command == "render" and child.result_dir == str(tmp_path) and child.case == 3
    assert cli_media._video_options(child) == cli_media._video_options(args)
    plain = parser.parse_args(["run", "parking", "--video", "v.mp4"])
    assert cli_media._video_options(parser.parse_args(cli_media._video_argv(plain, tmp_path, tmp_path / "v.mp4"))) \
        == cli_media._video_options(plain)


def _exit_code(argv: list[str]) -> int:
    """main's return value, or the code of the SystemExit that argparse raises for a usage error."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code)


@pytest.mark.parametrize("argv, message", [
    (["run", "{scenario}", "--report"], "--report writes DIR/report.html: give --output DIR too"),
    (["run", "{scenario}", "--video", "x.avi"], "expected a file name ending in .mp4 or .gif"),
    (["run", "{scenario}", "--video", "x.mp4", "--case", "2"], "--case 2: the scenario has 2 case(s), 0 to 1"),
    (["run", "{scenario}", "--video", "x.mp4", "--fps", "-1"], "fps -1.0: expected a positive number"),
    (["render", "{empty}"], "result.json: file not found"),
    (["render", "{empty}/nowhere"], "not a directory"),
    (["render", "{empty}", "--size", "64"], "expected WIDTHxHEIGHT"),
    (["plot", "{empty}"], "result.json: file not found"),
])
def test_bad_input_exits_2_with_a_message(argv, message, scenario_file, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert _exit_code([a.format(scenario=scenario_file, empty=tmp_path) for a in argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not list(tmp_path.glob("x.*")), "nothing is written, and nothing was run, for bad input"

