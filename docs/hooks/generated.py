"""mkdocs hook: pages generated from the code and the README, so they cannot drift.

- docs/reference/cli.md's `<!-- cli-reference -->` marker becomes the help of every `wmrsim`
  command, from the argparse parser (wmrsim.cli.build_parser);
- docs/index.md's `<!-- readme` marker line becomes the README, its links made the site's
  (``docs/X`` -> ``X``, the changelog page for CHANGELOG.md).
"""

from __future__ import annotations

import argparse
import os
import re
from pathlib import Path

MARKER = "<!-- cli-reference -->"
README_MARKER = "<!-- readme"
ROOT = Path(__file__).resolve().parents[2]


def _commands(parser: argparse.ArgumentParser, prefix: str) -> list[tuple[str, argparse.ArgumentParser]]:
    out = [(prefix, parser)]
    for action in parser._actions:  # argparse keeps its subcommands here (no public API)
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                out.extend(_commands(sub, f"{prefix} {name}"))
    return out


def reference() -> str:
    """The Markdown of every command's `--help`, in the parser's order."""
    os.environ.setdefault("COLUMNS", "100")  # argparse wraps at the terminal's width
    from wmrsim.cli import build_parser

    parts = []
    for name, parser in _commands(build_parser(), "wmrsim"):
        parser.prog = name
        parts.append(f"## `{name}`\n\n```text\n{parser.format_help().rstrip()}\n```\n")
    return "\n".join(parts)


def readme() -> str:
    """The README with its links relative to docs/."""
    text = (ROOT / "README.md").read_text()
    text = re.sub(r"\]\(docs/", "](", text)
    return text.replace("](CHANGELOG.md)", "](changelog.md)")


def on_page_markdown(markdown: str, page, config, files) -> str:  # noqa: ARG001 - mkdocs' hook signature
    if MARKER in markdown:
        return markdown.replace(MARKER, reference())
    if markdown.startswith(README_MARKER):
        return readme()
    return markdown
