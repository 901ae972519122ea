"""The README's examples are real: every scenario of its "Scenario format" section loads, one per
task type, and its Quickstart block is the two commands .ci/run executes."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

import wmrsim
from wmrsim.tasks import TASKS

README = (Path(__file__).parents[1] / "README.md").read_text()


def _section(title: str) -> str:
    start = README.index(f"\n## {title}\n")
    end = README.find("\n## ", start + 1)
    return README[start:end]


def test_every_scenario_in_the_scenario_format_section_loads_one_per_task_type():
    blocks = re.findall(r"```yaml\n(.*?)```", _section("Scenario format"), re.S)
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
