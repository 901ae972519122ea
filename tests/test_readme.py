"""The README is a front page that stays true: its Quickstart block is the two commands .ci/run
executes, its scenario table is generated from the bundled files, it stays under 300 lines, and
every scenario of docs/scenarios.md's "Scenario format" section loads, one per task type."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

import wmrsim
from wmrsim.tasks import TASKS

ROOT = Path(__file__).parents[1]
README = (ROOT / "README.md").read_text()
SCENARIOS_PAGE = (ROOT / "docs" / "scenarios.md").read_text()


def _section(title: str, text: str = README) -> str:
    start = text.index(f"\n## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start:end]


def test_every_scenario_in_the_scenario_format_section_loads_one_per_task_type():
    blocks = re.findall(r"```yaml\n(.*?)```", _section("Scenario format", SCENARIOS_PAGE), re.S)
    types = []
    for block in blocks:
        data = yaml.safe_load(block)
        scenario = wmrsim.load_scenario(data)
        assert scenario.name == data["name"]
        types.append(scenario.task.type)
    assert sorted(types) == sorted(TASKS.names())  # one example of each task type


def test_the_quickstart_block_is_two_commands_run_from_the_clone_root():
    section = _section("Quickstart")
    (block,) = re.findall(r"```bash\n(.*?)```", section, re.S)
    assert block.splitlines() == ["pip install . && wmrsim run parking", "pip install -e '.[test]' && pytest"]
    assert "root of your clone" in section and "virtualenv" in section
    assert "shared/seeds" not in README


def test_the_scenario_table_is_generated_from_the_bundled_files():
    from wmrsim import catalog
    from wmrsim.scenario import bundled_scenarios

    assert catalog.current(README) == catalog.block(), (
        "the README's scenario table is stale: python -m wmrsim.catalog --readme README.md")
    for name in bundled_scenarios():  # every one of them, skid_* included
        assert f"| `{name}` |" in README


def test_the_readme_is_a_front_page_with_pictures_and_links():
    assert README.count("\n") < 300
    pictures = re.findall(r"!\[[^\]]*\]\((docs/images/[^)]+)\)", README)
    assert len(pictures) >= 4
    for target in pictures + re.findall(r"\]\((docs/[^)#]+)", README):
        assert (ROOT / target).is_file(), target
