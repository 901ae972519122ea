"""The newcomer's path: the package's public surface, `--version`, and `wmrsim describe`."""

from __future__ import annotations

import re
from importlib import metadata

import pytest
from pydantic import Field

import wmrsim
from wmrsim.cli import main
from wmrsim.controllers import CONTROLLERS
from wmrsim.controllers.base import Controller, ControllerParams, describe_parameters, stability_conditions
from wmrsim.kinematics import Twist

BUILTIN = [n for n in CONTROLLERS.names() if CONTROLLERS.get(n).__module__.startswith("wmrsim.")]


def test_import_exports_only_the_public_api():
    public = {name for name in dir(wmrsim) if not name.startswith("_")}
    # subpackages appear as attributes once imported; everything else must be in __all__
    submodules = {name for name in public if type(getattr(wmrsim, name)).__name__ == "module"}
    assert public - submodules == set(wmrsim.__all__) - {"__version__"}
    assert not {"os", "annotations"} & public
    namespace: dict = {}
    exec("from wmrsim import *", namespace)  # the star import gives exactly __all__
    assert set(namespace) - {"__builtins__"} == set(wmrsim.__all__)


def test_version_flag_prints_the_installed_version(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.strip() == f"wmrsim {metadata.version('wmrsim')}"
    assert wmrsim.__version__ == metadata.version("wmrsim")


class _Params(ControllerParams):
    gain: float = Field(2.5, gt=0.5, description="a gain [1/s] of the law", json_schema_extra={"source": "Doe 2001, eq. 7"})
    offset: float = Field(-0.25, ge=-1, le=0, description="an offset [m]")
    flag: float = Field(0.0, description="no unit given")

    def violated_conditions(self) -> list[str]:
        """offset < 0 keeps the law away from its singularity."""
        return []


class _Law(Controller):
    Params = _Params
    description = "a test law"
    reference = "Roe 1999, 'A test law'"

    def command(self, obs, t):
        return Twist(0.0, 0.0)


def test_describe_reads_default_unit_bounds_and_source_from_the_typed_parameters():
    rows = {row.name: row for row in describe_parameters(_Law)}
    assert list(rows) == ["gain", "offset", "flag"]
    assert (rows["gain"].default, rows["gain"].unit, rows["gain"].constraint) == ("2.5", "1/s", "> 0.5")
    assert rows["gain"].description == "a gain of the law" and rows["gain"].source == "Doe 2001, eq. 7"
    assert (rows["offset"].unit, rows["offset"].constraint) == ("m", ">= -1, <= 0, stability condition")
    assert rows["offset"].source == "Roe 1999, 'A test law'"  # falls back to the controller's reference
    assert (rows["flag"].unit, rows["flag"].constraint) == ("", "-")
    assert stability_conditions(_Law) == "offset < 0 keeps the law away from its singularity."


@pytest.mark.parametrize("name", BUILTIN)
def test_every_builtin_parameter_has_a_unit_and_describe_shows_it(name, capsys):
    cls = CONTROLLERS.get(name)
    params = cls.Params.model_fields
    assert main(["describe", name]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"{name}: {cls.description}") and cls.reference in out
    for row in describe_parameters(cls):
        if params[row.name].annotation in (float, float | None):
            assert row.unit, f"{name}.{row.name}: put the unit in [...] in the Field description"
        assert re.search(rf"^    {re.escape(row.name)} = {re.escape(row.default)}  \[", out, re.M), row.name
        default = params[row.name].default
        if isinstance(default, float) and name != "open_loop":  # the printed default is the one that runs
            assert float(row.default) == getattr(cls.Params(), row.name)


def test_list_params_is_describe_and_an_unknown_name_exits_2(capsys):
    assert main(["list", "--params", "kanayama"]) == 0
    listed = capsys.readouterr().out
    assert main(["describe", "kanayama"]) == 0
    assert capsys.readouterr().out == listed and "k2 = 10.0  [1/m^2]" in listed
    assert main(["describe", "kanayam"]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'kanayama'" in err and "Traceback" not in err


def test_describe_prints_choices_as_yaml_writes_them_and_the_reference_once(capsys):
    assert main(["describe", "goalkeeper"]) == 0
    out = capsys.readouterr().out
    assert "u_law = 'ball'  [-]" in out and "<SpeedLaw" not in out
    reference = CONTROLLERS.get("goalkeeper").reference
    assert out.count(reference) == 1  # in the header; a parameter names a source only when it has its own
    assert "source: wmrsim's choice: the notes leave u open" in out
