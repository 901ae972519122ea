"""The HTML report: every referenced file exists beside the page, and the metrics table shows
each case's metrics and verdict as the result JSON has them."""

from __future__ import annotations

import json
from html.parser import HTMLParser
from pathlib import Path

from wmrsim.report import ReportEntry, entry_from_dir, write_report


class _Page(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.refs: list[tuple[str, str]] = []  # (tag, src)
        self.rows: list[list[str]] = []
        self._row: list[str] | None = None
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag in ("img", "video") and "src" in attrs:
            self.refs.append((tag, attrs["src"]))
        if tag == "tr":
            self._row = []
        if tag in ("td", "th") and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append(" ".join("".join(self._cell).split()))
            self._cell = None
        if tag == "tr" and self._row is not None:
            self.rows.append(self._row)
            self._row = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def _parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text())
    return page


def _fake_media(directory: Path) -> None:
    for name in ("xy.png", "errors.png", "velocities.png", "torques.png"):
        (directory / name).write_bytes(b"\x89PNG")
    (directory / "case_0.mp4").write_bytes(b"\0")


def test_report_references_existing_plots_and_video_and_has_the_metrics_table(recorded_dir):
    _fake_media(recorded_dir)
    page_path = write_report([entry_from_dir(recorded_dir)], recorded_dir)
    page = _parse(page_path)
    srcs = {src for _, src in page.refs}
    assert {"xy.png", "errors.png", "velocities.png", "torques.png"} <= srcs
    assert ("video", "case_0.mp4") in page.refs
    for _, src in page.refs:
        assert (page_path.parent / src).is_file(), src

    result = json.loads((recorded_dir / "result.json").read_text())
    header = next(r for r in page.rows if r and r[0] == "case")
    for name in result["metrics"]:
        assert any(cell.startswith(name) for cell in header), name
    scored = next(cell for cell in header if cell.startswith("path_length"))
    assert "pass ≥ 0.05" in scored
    case_rows = [r for r in page.rows if r and r[0].isdigit()]
    assert len(case_rows) == len(result["cases"])
    for row, case in zip(case_rows, result["cases"]):
        assert row[3] == ("PASS" if case["passed"] else "FAIL")
        column = next(i for i, cell in enumerate(header) if cell.startswith("path_length"))
        assert float(row[column]) == float(f"{case['metrics']['path_length']:.4g}")
    assert any(r[0] == "worst case" for r in page.rows)


def test_report_of_several_scenarios_links_each_and_counts_passes(recorded_dir, tmp_path):
    entry = entry_from_dir(recorded_dir)
    failing = dict(entry.result, scenario="<b>other</b>", passed=False)
    page_path = write_report([entry, ReportEntry(result=failing)], tmp_path / "bench")
    text = page_path.read_text()
    assert "1 of 2 scenarios passed" in text
    assert 'href="#scenario-0"' in text and 'href="#scenario-1"' in text
    assert "&lt;b&gt;other&lt;/b&gt;" in text and "<b>other</b>" not in text
    for _, src in _parse(page_path).refs:  # paths relative to the page, which is elsewhere now
        assert (page_path.parent / src).resolve().is_file(), src
