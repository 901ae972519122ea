"""Plain-text tables that fit a terminal: the columns that matter most, titles wrapped at ``_``.

``wmrsim run`` and ``wmrsim bench`` print their tables through :func:`render`. With a ``width``
(the CLI's default, :data:`WIDTH` = 120 characters) a table keeps its columns in the order of their
``priority`` for as long as they fit, and a title may wrap over up to :data:`MAX_TITLE_LINES` lines,
after an underscore or at a space (``final_position_`` over ``error* [m]``): the titles are as low
as they can be while every ``essential`` column fits, and where no height fits them all, the height
that shows the most columns is taken. The columns left out are named by :func:`more_note`
(``3 more columns: --wide (...)``). With ``width=None`` (``--wide``) every column is printed with its
title on one line, as the tables were before.
"""

from __future__ import annotations

import re
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass

#: the width [characters] tables and their notes fit by default (``--wide``: no limit)
WIDTH = 120
#: the most lines a column title wraps over
MAX_TITLE_LINES = 4
GAP = "  "


@dataclass(frozen=True)
class Column:
    """One column: its ``title`` (as ``--wide`` prints it), one cell per row, its alignment, and
    ``priority`` (the lowest is kept first; ties in column order); ``essential``: the titles wrap
    over more lines before such a column is left out; ``name``: how :func:`more_note` calls it when
    it is left out (default: the title)."""

    title: str
    cells: Sequence[str]
    right: bool = False
    priority: int = 0
    name: str = ""
    essential: bool = False

    @property
    def label(self) -> str:
        return self.name or self.title


def _pieces(title: str) -> list[tuple[str, str]]:
    """(separator before, text) of each piece a title may break before: words, and the parts of a
    word after each ``_``; a bracketed group (``[N m]``, ``(x, y, theta)``) is never broken."""
    out = []
    for word in re.findall(r"\[[^\]]*\]|\([^)]*\)|\S+", title):
        for k, part in enumerate(re.findall(r"[^_]*_|[^_]+", word)):
            out.append(("" if k else " ", part))
    return out


def wrap_title(title: str, width: int) -> list[str]:
    """``title`` in lines of at most ``width`` (a piece longer than that gets a line of its own)."""
    lines: list[str] = []
    for sep, part in _pieces(title):
        if lines and len(lines[-1]) + len(sep) + len(part) <= width:
            lines[-1] += sep + part
        else:
            lines.append(part)
    return lines or [""]


def _width(column: Column, lines: int) -> int:
    """The narrowest width at which ``column`` shows its cells and its title in at most ``lines`` lines."""
    cells = max((len(c) for c in column.cells), default=0)
    if lines <= 1:
        return max(cells, len(column.title))
    least = max(cells, *(len(p) for _, p in _pieces(column.title)), 1)
    return next(w for w in range(least, max(least, len(column.title)) + 1) if len(wrap_title(column.title, w)) <= lines)


def _chosen(columns: Sequence[Column], widths: Sequence[int], width: int) -> list[int]:
    """The indices kept: by priority, while they fit; the first (highest-priority) one always."""
    order = sorted(range(len(columns)), key=lambda j: (columns[j].priority, j))
    kept, used = [], -len(GAP)
    for j in order:
        if kept and used + len(GAP) + widths[j] > width:
            break
        kept.append(j)
        used += len(GAP) + widths[j]
    return sorted(kept)


def render(columns: Sequence[Column], *, width: int | None = WIDTH) -> tuple[list[str], list[Column]]:
    """(the table's lines: title lines, a rule of dashes, one line per row; the columns left out).

    ``width=None`` keeps every column, each title on one line."""
    if width is None:
        kept, height = list(range(len(columns))), 1
        widths = [_width(c, 1) for c in columns]
    else:
        needed = {j for j, c in enumerate(columns) if c.essential}
        best: tuple[list[int], int, list[int]] | None = None
        for height in range(1, MAX_TITLE_LINES + 1):
            trial = [_width(c, height) for c in columns]
            kept = _chosen(columns, trial, width)
            if needed <= set(kept):  # the lowest titles that show every essential column
                best = (kept, height, trial)
                break
            if best is None or len(kept) > len(best[0]):
                best = (kept, height, trial)
        kept, height, widths = best  # type: ignore[misc]
    shown = [columns[j] for j in kept]
    sizes = [widths[j] for j in kept]
    titles = [wrap_title(c.title, w) if height > 1 else [c.title] for c, w in zip(shown, sizes)]
    rows = max((len(c.cells) for c in columns), default=0)

    def line(cells: Sequence[str]) -> str:
        return GAP.join(t.rjust(w) if c.right else t.ljust(w) for t, w, c in zip(cells, sizes, shown)).rstrip()

    tall = max((len(t) for t in titles), default=1)
    out = [line([(([""] * (tall - len(t))) + t)[k] for t in titles]) for k in range(tall)]  # bottom-aligned
    out.append(line(["-" * w for w in sizes]))
    out += [line([c.cells[i] if i < len(c.cells) else "" for c in shown]) for i in range(rows)]
    return out, [c for j, c in enumerate(columns) if j not in kept]


def more_note(hidden: Sequence[Column], *, width: int | None = WIDTH) -> str | None:
    """``N more columns: --wide (a, b, ...)``: the columns :func:`render` left out, on one line of at
    most ``width``; None when none was."""
    if not hidden:
        return None
    head = f"{len(hidden)} more column{'s' if len(hidden) > 1 else ''}: --wide"
    names = [c.label for c in hidden]
    for k in range(len(names), 0, -1):
        text = f"{head} ({', '.join(names[:k])}{', ...' if k < len(names) else ''})"
        if width is None or len(text) <= width:
            return text
    return head


#: a space :func:`wrap` never breaks at (it prints as a plain space): ``keep("x <= 0.01 m")``
NBSP = "\u00a0"


def keep(text: str) -> str:
    """``text`` with its spaces made ones :func:`wrap` never breaks at (one item of a list, one bound)."""
    return text.replace(" ", NBSP)


def wrap(text: str, *, width: int | None = WIDTH) -> str:
    """Each line of ``text`` wrapped at spaces to ``width`` (None: unchanged); a continuation is
    indented two spaces beyond its line. A word longer than the width is never split, nor is a
    run of words joined by :func:`keep`."""
    if width is None:
        return text.replace(NBSP, " ")
    out = []
    for line in text.split("\n"):
        indent = line[: len(line) - len(line.lstrip())]
        out += textwrap.wrap(line, width, initial_indent="", subsequent_indent=indent + "  ", break_long_words=False,
                             break_on_hyphens=False, drop_whitespace=True) if len(line) > width else [line]
    return "\n".join(out).replace(NBSP, " ")


def columns_of(lines: Sequence[str]) -> list[dict[str, str]]:
    """Read a table :func:`render` printed back: one dict per row, title -> cell (the title's lines
    joined as they were wrapped: after ``_`` directly, else with a space). For tests and scripts."""
    rule = next(k for k, line in enumerate(lines) if line and set(line) <= {"-", " "})
    spans = [(m.start(), m.end()) for m in re.finditer(r"-+", lines[rule])]
    titles = []
    for a, b in spans:
        parts = [line[a:b].strip() for line in lines[:rule] if line[a:b].strip()]
        title = ""
        for part in parts:
            title += part if (not title or title.endswith("_")) else " " + part
        titles.append(title)
    gaps = [(b, a) for (_, b), (a, _) in zip(spans, spans[1:])] + [(spans[-1][1], None)]
    rows = []
    for line in lines[rule + 1:]:  # a row has nothing but spaces between the columns and after the last
        if not line.strip() or any(line[a:b].strip() for a, b in gaps) or re.match(r"\d+ more columns?: ", line):
            break
        row = {t: line[a:b].strip() for t, (a, b) in zip(titles, spans)}
        if len(spans) > 1 and sum(1 for cell in row.values() if cell) < 2:  # a note within the first column
            break
        rows.append(row)
    return rows
