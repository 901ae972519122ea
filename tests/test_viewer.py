"""`wmrsim view` and Gymnasium's render_mode="human" need a display: headless, both refuse at once
with the reason and the offscreen alternative (this machine has no display; the window itself is
not tested here)."""

from __future__ import annotations

import time

import pytest

from wmrsim import viewer
from wmrsim.cli import main


@pytest.fixture
def headless(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(viewer.sys, "platform", "linux")


def test_view_refuses_without_a_display_before_loading_anything(headless, capsys, monkeypatch):
    import wmrsim

    monkeypatch.setattr(wmrsim, "load_scenario", lambda *a, **k: pytest.fail("loaded a scenario"), raising=False)
    began = time.perf_counter()
    assert main(["view", "parking"]) == 2
    err = capsys.readouterr().err
    assert time.perf_counter() - began < 1.0
    assert "no display" in err and "DISPLAY" in err and "--video" in err and "Traceback" not in err


def test_a_display_variable_is_what_the_check_reads(monkeypatch):
    monkeypatch.setattr(viewer.sys, "platform", "linux")
    monkeypatch.setenv("DISPLAY", ":0")
    assert viewer.display_problem() is None
    monkeypatch.delenv("DISPLAY")
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert "no display" in viewer.display_problem()


def test_gymnasium_human_render_refuses_headless(headless):
    gymnasium = pytest.importorskip("gymnasium")
    import wmrsim.env  # noqa: F401 - registers wmrsim/<scenario>-v0

    with pytest.raises(RuntimeError, match=r"render_mode='human': no display.*render_mode='rgb_array'"):
        gymnasium.make("wmrsim/parking-v0", render_mode="human")


def test_view_checks_the_case_index():
    import wmrsim

    scenario = wmrsim.load_scenario("parking")
    with pytest.raises(viewer.ViewerError, match=r"--case 8: the scenario has cases 0..7"):
        viewer.view(scenario, case=8)
