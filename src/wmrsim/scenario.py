"""YAML scenario -> validated, frozen :class:`Scenario`.

Loading never evaluates anything: YAML goes through a safe loader (:class:`YamlLoader`), ``--set``
values too. Every error names the file, the key path, the value given and what was expected, with
"did you mean" for unknown names, and is raised as :class:`ScenarioError` (the CLI turns it into
exit code 2). Every number must be finite, and the world is checked before anything runs
(``preflight.py``: memory for the recording, start poses inside an obstacle).
"""

from __future__ import annotations

import copy
import difflib
import math
import os
import re
import typing
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import mujoco
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from wmrsim import compute_time
from wmrsim.actuators import ActuatorSpec, DriveTrain, problems as drive_problems, resolve as resolve_drive
from wmrsim.controllers import CONTROLLERS
from wmrsim.disturbances import Disturbances, Surface
from wmrsim.dynamics import INNER_LOOPS
from wmrsim.kinematics import Pose
from wmrsim.limits import CommandLimits
from wmrsim.metrics import METRICS, estimation_metrics
from wmrsim.preflight import step_problems, world_problems
from wmrsim.registry import UnknownNameError
from wmrsim.resources import scenario_dir
from wmrsim.robots import ROBOTS
from wmrsim.robots.base import Robot
from wmrsim.sensing import DelaySpec, SensingSpec
from wmrsim.tasks import TASKS, parse_pose
from wmrsim.tyres import TyreSpec, Tyres, resolve as resolve_tyres, problems as tyre_problems


class ScenarioError(ValueError):
    """Bad scenario input. ``str()`` is the full message: file, key path, value, expectation.

    ``blame`` names, per problem, the ``--set`` argument that caused it (None: the file did); that
    problem's line then begins with the argument as given (``--set duration=ten: duration: ...``)
    instead of the file."""

    def __init__(self, source: str, problems: list[tuple[str, str]], *,
                 blame: typing.Sequence[str | None] = ()) -> None:
        self.source = source
        self.problems = problems
        self.blame: list[str | None] = [*blame, *[None] * (len(problems) - len(blame))][: len(problems)]
        lines = []
        for (key, message), item in zip(problems, self.blame):
            where = source if item is None else set_argument(item)
            lines.append(f"{where}: {key}: {message}" if key else f"{where}: {message}")
        super().__init__("\n".join(lines))

    def __str__(self) -> str:
        return self.args[0]


class YamlLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that also reads YAML 1.2 floats such as ``1e6`` and ``-2E-3``.

    PyYAML follows YAML 1.1, where a float needs a dot (``1.0e6``), so ``1e6`` is read as the
    string ``'1e6'``; YAML 1.2 (and every other YAML library) reads it as a number.
    """


class YamlDumper(yaml.SafeDumper):
    """``yaml.SafeDumper`` that quotes strings :class:`YamlLoader` would read as floats (``'1e6'``)."""


_YAML12_FLOAT = re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)
                              |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+))$""", re.X)


class _BundledLoader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """:class:`YamlLoader`'s rules on libyaml's parser (when PyYAML has it), about ten times faster.

    Used for the bundled scenarios only (``wmrsim list`` and ``bench`` read them all), which a test
    reads with both loaders to the same values; any error there is reported by :class:`YamlLoader`.
    """


for _cls in (YamlLoader, YamlDumper, _BundledLoader):
    _cls.add_implicit_resolver("tag:yaml.org,2002:float", _YAML12_FLOAT, list("-+0123456789."))


def load_yaml(text: str) -> Any:
    """Parse YAML text with :class:`YamlLoader` (safe: no Python objects are built)."""
    return yaml.load(text, Loader=YamlLoader)  # noqa: S506 - YamlLoader is a SafeLoader


def dump_yaml(data: Any, **options: Any) -> str:
    """YAML text of plain data that :func:`load_yaml` reads back to the same values."""
    return yaml.dump(data, Dumper=YamlDumper, **options)


#: deepest nesting of lists and mappings accepted in a scenario
MAX_DEPTH = 32
#: problems listed at most for one scenario
_MAX_PROBLEMS = 20


def value_problems(raw: Any) -> list[tuple[str, str]]:
    """(key path, message) for every number that is not finite (NaN, inf, or an integer beyond
    the float range) and every value nested deeper than :data:`MAX_DEPTH`. Iterative, so a deep
    document cannot exhaust the stack, and each list or mapping is visited once (YAML aliases)."""
    problems: list[tuple[str, str]] = []
    seen: set[int] = set()
    stack: list[tuple[tuple[str, ...], Any]] = [((), raw)]
    while stack and len(problems) < _MAX_PROBLEMS:
        path, value = stack.pop()
        key = ".".join(path)
        if isinstance(value, (dict, list, tuple)):
            if len(path) > MAX_DEPTH:
                problems.append((key, f"nested more than {MAX_DEPTH} levels deep"))
                continue
            if id(value) in seen:
                continue
            seen.add(id(value))
            items = list(value.items()) if isinstance(value, dict) else list(enumerate(value))
            stack.extend(((*path, str(k)), v) for k, v in reversed(items))
        elif isinstance(value, float) and not math.isfinite(value):
            problems.append((key, f"got {value!r}: expected a finite number (NaN and infinity are not allowed)"))
        elif isinstance(value, int) and not isinstance(value, bool):
            try:
                float(value)
            except OverflowError:
                problems.append((key, f"got an integer of {len(str(abs(value)))} digits: expected a finite "
                                 "number (at most about 1.8e308)"))
    return problems


class Plant(str, Enum):
    mujoco = "mujoco"
    kinematic = "kinematic"


class Integrator(str, Enum):
    """MuJoCo's physics integrator (``mjtIntegrator``); docs/numerics.md compares them (RK4, the
    default, is converged at 1 ms where implicitfast carries millimetres of error)."""

    rk4 = "rk4"
    implicitfast = "implicitfast"
    euler = "euler"

    @property
    def mujoco(self) -> int:
        """The ``mujoco.mjtIntegrator`` value."""
        return int(getattr(mujoco.mjtIntegrator, f"mjINT_{self.name.upper()}"))


#: [Hz] the inner loop's default rate (``inner_loop.rate``); a physics step longer than its period
#: makes the default the physics rate (the inner loop at every step)
INNER_RATE = 1000.0


@dataclass(frozen=True)
class Component:
    """A registered component chosen by ``type`` with its validated parameters."""

    type: str
    params: BaseModel


@dataclass(frozen=True)
class Threshold:
    """A score bound on one metric: ``{max: X}`` and/or ``{min: X}``."""

    max: float | None = None
    min: float | None = None

    def passes(self, value: float | None) -> bool:
        if value is None or math.isnan(value):
            return False
        return (self.max is None or value <= self.max) and (self.min is None or value >= self.min)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. Built by :func:`load_scenario`; see README "Scenario format"."""

    name: str
    description: str
    tags: tuple[str, ...]
    robot: str
    plant: Plant
    duration: float
    timestep: float
    control_period: float
    starts: tuple[Pose, ...]
    task: Component
    controller: Component
    inner_loop: Component
    limits: CommandLimits
    wheel_torque: float | None
    score: dict[str, Threshold]
    source: str = "<dict>"
    #: realism (docs/robustness.md), each off by default: what the controller senses, the motors,
    #: latencies, the floor, pushes
    sensing: SensingSpec = SensingSpec()
    actuators: ActuatorSpec = ActuatorSpec()
    delay: DelaySpec = DelaySpec()
    surface: Surface = Surface()
    disturbances: Disturbances = Disturbances()
    #: the resolved tyre model (None: MuJoCo's contact friction)
    tyres: Tyres | None = None
    #: the resolved drive train of the wheel-torque inputs (``actuators``; None: the MJCF's ideal source)
    drive: DriveTrain | None = None
    #: [Hz] the inner loop's rate (``inner_loop.rate``); its period is a whole number of physics steps
    inner_rate: float = INNER_RATE
    integrator: Integrator = Integrator.rk4
    #: [s] the recorded trajectory's row spacing (``record_period``; None: every physics step)
    record_period: float | None = None
    raw: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def steps_per_control(self) -> int:
        """Physics steps per control period."""
        return round(self.control_period / self.timestep)

    @property
    def steps_per_record(self) -> int:
        """Physics steps per recorded row (``record_period``; 1: every step)."""
        return 1 if self.record_period is None else round(self.record_period / self.timestep)

    @property
    def steps_per_inner(self) -> int:
        """Physics steps per inner-loop update (the inner loop holds its inputs in between)."""
        return round(1.0 / (self.inner_rate * self.timestep))

    @property
    def inner_period(self) -> float:
        """[s] the inner loop's period: a whole number of physics steps."""
        return self.steps_per_inner * self.timestep

    @property
    def rates(self) -> dict[str, Any]:
        """The three clocks and the integrator, as the bench records them."""
        return {"timestep": self.timestep, "inner_rate": self.inner_rate, "control_period": self.control_period,
                "integrator": self.integrator.value}


class _Top(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    name: str
    description: str = ""
    tags: tuple[str, ...] = ()
    robot: str = "diffdrive"
    plant: Plant = Plant.mujoco
    duration: float = Field(gt=0, description="simulated time per case [s]")
    timestep: float = Field(0.001, gt=0, description="physics step [s]")
    control_period: float = Field(0.01, gt=0, description="kinematic controller period [s]")
    integrator: Integrator = Field(Integrator.rk4, description="MuJoCo's physics integrator")
    record_period: float | None = Field(None, gt=0, description="recorded trajectory's row spacing [s], a whole "
                                        "multiple of timestep (null: every physics step); maxima, saturation, "
                                        "effort and energy still count every step")
    start: Any
    task: dict[str, Any]
    controller: dict[str, Any]
    inner_loop: dict[str, Any] = {"type": "computed_torque"}
    limits: dict[str, Any] = {}
    score: dict[str, Any] = {}
    sensing: dict[str, Any] = {}
    actuators: dict[str, Any] = {}
    delay: dict[str, Any] = {}
    surface: dict[str, Any] = {}
    disturbances: dict[str, Any] = {}
    tyres: dict[str, Any] = {}
    force: bool = Field(False, description="run gains that break the controller's conditions")

    @field_validator("start", mode="before")
    @classmethod
    def _starts(cls, value: Any) -> tuple[Pose, ...]:
        if isinstance(value, (list, tuple)) and value and isinstance(value[0], (list, tuple, dict)):
            return tuple(parse_pose(v) for v in value)
        return (parse_pose(value),)


class _Limits(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    v_max: float | None = Field(None, gt=0, description="[m/s]")
    omega_max: float | None = Field(None, gt=0, description="[rad/s]")
    a_max: float | None = Field(None, gt=0, description="[m/s^2]")
    alpha_max: float | None = Field(None, gt=0, description="[rad/s^2]")
    wheel_torque: float | None = Field(None, gt=0, description="[N m], at most the actuator range")
    a_brake_max: float | None = Field(None, gt=0, description="[m/s^2] deceleration while |v| falls")
    a_reverse_max: float | None = Field(None, gt=0, description="[m/s^2] acceleration speeding up backwards")
    jerk_max: float | None = Field(None, gt=0, description="[m/s^3] rate of change of dv/dt")


class _Bound(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    max: float | None = None
    min: float | None = None


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _model_at(model: type[BaseModel], loc: list[str]) -> type[BaseModel]:
    """The nested pydantic model at key path ``loc`` below ``model`` (list indices skipped), for
    naming the keys an unknown key could have been; ``model`` itself where the path leaves models."""
    current = model
    for part in loc:
        field_info = current.model_fields.get(part)
        if field_info is None:
            continue  # a list index, or a key of a plain mapping
        found = None
        pending = [field_info.annotation]
        while pending:
            kind = pending.pop()
            if isinstance(kind, type) and issubclass(kind, BaseModel):
                found = kind
                break
            pending.extend(typing.get_args(kind))
        if found is None:
            return current
        current = found
    return current


def pydantic_problems(exc: ValidationError, prefix: str, model: type[BaseModel]) -> list[tuple[str, str]]:
    """(key path, message) pairs for a pydantic error, with "did you mean" for unknown keys."""
    problems = []
    for err in exc.errors():
        loc = [str(p) for p in err["loc"]]
        key = ".".join([prefix, *loc] if prefix else loc)
        if err["type"] == "extra_forbidden":
            known = list(_model_at(model, loc[:-1]).model_fields)
            close = difflib.get_close_matches(loc[-1], known, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            problems.append((key, f"unknown key{hint}; expected one of: {', '.join(known)}"))
        elif err["type"] == "missing":
            problems.append((key, "required key is missing"))
        else:
            msg = err["msg"]
            if msg.startswith("Value error, "):
                msg = msg[len("Value error, ") :]
            given = f"got {_describe(err['input'])}: " if "input" in err and err["type"] != "value_error" else ""
            field_info = model.model_fields.get(loc[0]) if loc else None
            unit = f" {field_info.description}" if field_info is not None and field_info.description else ""
            problems.append((key, f"{given}{msg}{' —' + unit if unit else ''}"))
    return problems


def _component(section: dict[str, Any], key: str, registry: Any, problems: list[tuple[str, str]]) -> Component | None:
    if not isinstance(section, dict):
        problems.append((key, f"expected a mapping with a 'type', got {_describe(section)}"))
        return None
    kind = section.get("type")
    if kind is None:
        problems.append((f"{key}.type", f"required key is missing; expected one of: {', '.join(registry.names())}"))
        return None
    if not isinstance(kind, str):
        problems.append((f"{key}.type", f"got {_describe(kind)}: expected a name, one of: {', '.join(registry.names())}"))
        return None
    try:
        cls = registry.get(kind)
    except UnknownNameError as exc:
        problems.append((f"{key}.type", str(exc)))
        return None
    params_cls = cls.Params
    try:
        params = params_cls.model_validate({k: v for k, v in section.items() if k != "type"})
    except ValidationError as exc:
        problems.extend(pydantic_problems(exc, key, params_cls))
        return None
    return Component(kind, params)


def set_argument(item: str) -> str:
    """``--set ITEM`` as a message names it: as given, or quoted where it holds spaces or characters
    that would not print (``--set duration=ten``, ``--set 'a b=1'``)."""
    return f"--set {item}" if item and item.isprintable() and not any(c.isspace() for c in item) else f"--set {item!r}"


def _set_path(data: dict[str, Any], path: str, value: Any) -> None:
    """Set ``data`` at the dotted ``path`` (list items by index), making missing mappings on the way;
    ValueError saying why where the path cannot be set (an index past a list's end, a key under a number)."""
    parts = path.split(".")
    node: Any = data
    for i, part in enumerate(parts):
        here = ".".join(parts[:i]) or "the scenario"
        if isinstance(node, list):
            if not re.fullmatch(r"-?[0-9]+", part.strip()):
                raise ValueError(f"{here} is a list: expected an item index (0 to {len(node) - 1}), got {part!r}")
            index = int(part)
            if not -len(node) <= index < len(node):
                raise ValueError(f"{here} is a list of {len(node)} item(s): index {index} is past its end" if node
                                 else f"{here} is an empty list: it has no item {index}")
            if i == len(parts) - 1:
                node[index] = value
                return
            node = node[index]
        elif isinstance(node, dict):
            if i == len(parts) - 1:
                node[part] = value
                return
            node = node.setdefault(part, {})
        else:
            raise ValueError(f"{here} is {_describe(node)}, not a mapping or a list, so it has no key {part!r}")


def apply_overrides(raw: dict[str, Any], overrides: list[str], source: str) -> dict[str, Any]:
    """Apply ``key.path=value`` overrides; values are parsed as YAML (:func:`load_yaml`, safe).

    A malformed argument raises :class:`ScenarioError` that names it (``--set =3: expected
    key.path=value ...``), not the file."""
    for item in overrides:
        if "=" not in item:
            raise ScenarioError(source, [("", "expected key.path=value (a key path, '=', a YAML value)")],
                                blame=[item])
        path, text = item.split("=", 1)
        if any(not part.strip() for part in path.split(".")):
            raise ScenarioError(source, [("", "expected key.path=value with a key before '=' and no empty part "
                                              "between dots (e.g. controller.k_rho=2)")], blame=[item])
        try:
            value = load_yaml(text)
        except yaml.YAMLError as exc:
            raise ScenarioError(source, [(path, f"the value {text!r} is not valid YAML: {exc}")],
                                blame=[item]) from None
        except RecursionError:
            raise ScenarioError(source, [(path, f"the value is nested too deeply (at most {MAX_DEPTH} levels)")],
                                blame=[item]) from None
        try:
            _set_path(raw, path, value)
        except ValueError as exc:
            raise ScenarioError(source, [(path, f"cannot set this path in {source}: {exc}")], blame=[item]) from None
    return raw


def looks_like_path(argument: str | Path) -> bool:
    """Whether a scenario argument names a file, not a bundled scenario: it holds a path separator
    (``./parking``, ``runs/parking``) or ends in ``.yaml`` or ``.yml``."""
    text = str(argument)
    return any(sep in text for sep in (os.sep, os.altsep) if sep) or text.lower().endswith((".yaml", ".yml"))


def _bundled_file(argument: str | Path) -> Path | None:
    """The bundled scenario that a bare name means (``parking`` -> .../parking.yaml), or None."""
    if looks_like_path(argument) or not str(argument).strip("."):
        return None
    bundled = scenario_dir() / f"{argument}.yaml"
    return bundled if bundled.is_file() else None


def resolve_path(name_or_path: str | Path) -> Path:
    """A scenario file path, or the bundled scenario of that name (``parking`` -> parking.yaml).

    A bundled name wins over a local file or folder of that name (a run's ``--output parking``
    folder, a copied ``parking.yaml``) unless the argument looks like a path
    (:func:`looks_like_path`: ``./parking``, ``parking.yaml``); :func:`shadow_note` words the note
    that the CLI prints when both exist. Any other bare name is read as a local file."""
    bundled = _bundled_file(name_or_path)
    if bundled is not None:
        return bundled
    path = Path(name_or_path)
    if path.is_dir():
        expected = "a scenario YAML file" + ("" if looks_like_path(name_or_path) else " or a bundled scenario name")
        raise ScenarioError(str(path), [("", f"is a folder; expected {expected}")])
    if path.is_file():
        return path
    names = bundled_scenarios()
    if looks_like_path(name_or_path):
        stem = path.name.rsplit(".", 1)[0]
        hint = (f"; the bundled scenario of that name is {stem!r} (give it without {path.suffix})"
                if path.name != stem and stem in names and str(path) == path.name else "")
        raise ScenarioError(str(path), [("", f"file not found{hint}")])
    close = difflib.get_close_matches(str(name_or_path), names, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise ScenarioError(str(name_or_path), [("", f"no such file or bundled scenario{hint}; bundled: {', '.join(names)}")])


def shadow_note(argument: str | Path) -> str | None:
    """When a bare name was taken as the bundled scenario although a local file answers to it too
    (``parking`` beside ``./parking`` or ``./parking.yaml``), a line saying which was taken and how
    to get the other; else None. (A local folder is never a scenario, so it gets no note.)"""
    if _bundled_file(argument) is None:
        return None
    text = str(argument)
    local = [name for name in (text, f"{text}.yaml", f"{text}.yml") if Path(name).is_file()]
    if not local:
        return None
    return (f"{text}: took the bundled scenario {text!r}; for the file here, give "
            + " or ".join(f"./{name}" for name in local))


def bundled_scenarios() -> list[str]:
    return sorted(p.stem for p in scenario_dir().glob("*.yaml"))


def read_text(path: Path) -> str:
    """The UTF-8 text of ``path``; :class:`ScenarioError` for a file that cannot be read or is not text."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(str(path), [("", f"cannot read file: {exc.strerror or exc}")]) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(str(path), [("", f"not a UTF-8 text file (byte 0x{data[exc.start]:02x} at offset "
                                         f"{exc.start}); expected YAML text")]) from None


def _load_bundled(text: str, path: Path) -> Any:
    """The YAML of a bundled scenario through :class:`_BundledLoader`; None for any other file, or
    when that loader fails (:class:`YamlLoader` then reads it and reports the problem)."""
    if path.parent.resolve() != scenario_dir().resolve():
        return None
    try:
        return yaml.load(text, Loader=_BundledLoader)  # noqa: S506 - a SafeLoader
    except Exception:
        return None


def read_yaml(path: Path) -> dict[str, Any]:
    text = read_text(path)
    try:
        raw = _load_bundled(text, path)
        if raw is None:
            raw = load_yaml(text)
    except RecursionError:
        raise ScenarioError(str(path), [("", f"nested too deeply (at most {MAX_DEPTH} levels)")]) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError(str(path), [("", f"invalid YAML at {where}{problem}")]) from None
    if not isinstance(raw, dict):
        raise ScenarioError(str(path), [("", f"expected a mapping of scenario keys, got {_describe(raw)}")])
    return raw


def load_scenario(
    source: str | Path | dict[str, Any], *, overrides: list[str] = (), force: bool = False, check_world: bool = True
) -> Scenario:
    """Load and validate a scenario from a path, a bundled name or a dict (which is left unchanged).

    ``check_world=False`` skips the checks that compile the world (``preflight.py``), e.g. to list
    scenarios without running them."""
    if isinstance(source, dict):
        problems = value_problems(source)  # before the copy: a deep dict must not exhaust the stack
        if problems:
            raise ScenarioError("<dict>", problems)
        raw, origin = copy.deepcopy(source), "<dict>"
    else:
        path = resolve_path(source)
        raw, origin = read_yaml(path), str(path)
    raw = apply_overrides(raw, list(overrides), origin)
    try:
        return validate(raw, origin, force=force, check_world=check_world)
    except ScenarioError as exc:
        raise _blame_overrides(exc, list(overrides)) from None


#: top-level keys that other keys' messages name (a coarse timestep breaks the control period; the
#: robot and its start decide a ball's overlap): a problem naming one that ``--set`` changed says so
_CROSS_KEYS = frozenset({"timestep", "control_period", "duration", "robot", "plant", "start", "integrator"})


def _blame_overrides(exc: ScenarioError, overrides: list[str]) -> ScenarioError:
    """``exc`` with each problem at (or under, or above) a key that ``--set`` changed blamed on that
    argument, not the file (``--set duration=ten: duration: got 'ten': ... (scenario parking.yaml)``):
    the most specific one at or above the key, else the last one below it. A problem the file is
    blamed for, whose message names a key that ``--set`` changed (a dotted path, or one of
    :data:`_CROSS_KEYS`: ``control_period: ... a whole multiple of timestep (0.5)``), says so
    (``(timestep from --set timestep=0.5)``)."""
    items = [(item.split("=", 1)[0].strip(), item) for item in overrides if "=" in item]
    if not items:
        return exc
    blame: list[str | None] = []
    problems = []
    for (key, message), given in zip(exc.problems, exc.blame):
        item = given
        if item is None and key:
            above = [(len(path), i) for i, (path, _) in enumerate(items) if key == path or key.startswith(path + ".")]
            below = [i for i, (path, _) in enumerate(items) if path.startswith(key + ".")]
            chosen = max(above)[1] if above else (below[-1] if below else None)
            item = items[chosen][1] if chosen is not None else None
            if item is not None:
                message += f" (scenario {exc.source})"
        if item is None:
            named = [(path, item) for path, item in items if ("." in path or path in _CROSS_KEYS)
                     and re.search(rf"(?<![\w.]){re.escape(path)}(?![\w.])", message)]
            if named:
                message += f" ({named[-1][0]} from {set_argument(named[-1][1])})"
        blame.append(item)
        problems.append((key, message))
    return ScenarioError(exc.source, problems, blame=blame)


def _whole(ratio: float) -> bool:
    """Whether ``ratio`` is a whole number of at least 1 (to 1e-9, relative)."""
    return math.isfinite(ratio) and abs(ratio - round(ratio)) <= 1e-9 * max(ratio, 1.0) and round(ratio) >= 1


def _rate_problem(rate: Any, timestep: float, control_period: float) -> str | None:
    """Why ``rate`` [Hz] cannot be the inner loop's (its period a whole number of physics steps,
    the control period a whole number of its periods); None if it can. The message names the
    admissible rates nearest to it."""
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not math.isfinite(rate) or rate <= 0:
        return f"got {_describe(rate)}: expected a rate in Hz, a number > 0"
    steps = 1.0 / (rate * timestep)
    whole_steps, whole_control = _whole(steps), _whole(control_period * rate)
    if whole_steps and whole_control:
        return None
    per_control = control_period / timestep
    divisors = [d for d in range(1, round(per_control) + 1) if round(per_control) % d == 0] if _whole(per_control) else []
    slower = [d for d in divisors if d > steps]
    faster = [d for d in divisors if d < steps]
    near = [f"{1.0 / (d * timestep):.4g} Hz" for d in (faster[-1:] + slower[:1])]
    hint = f"; the nearest admissible rates are {' and '.join(near)}" if near else ""
    if steps < 1.0:
        return (f"got {rate:g} Hz: its period {1.0 / rate:g} s is shorter than the physics step (timestep "
                f"{timestep:g} s){hint}, or refine timestep")
    if not whole_steps:
        return (f"got {rate:g} Hz: its period {1.0 / rate:g} s must be a whole number of physics steps "
                f"(timestep {timestep:g} s, {steps:.4g} steps){hint}")
    return (f"got {rate:g} Hz: control_period ({control_period:g} s) must be a whole number of inner-loop "
            f"periods ({1.0 / rate:g} s){hint}")


def validate(raw: dict[str, Any], origin: str, *, force: bool = False, check_world: bool = True) -> Scenario:
    """A :class:`Scenario` from its raw mapping, or :class:`ScenarioError` listing every problem.

    ``check_world`` also runs the checks of ``preflight.py`` (memory, starts inside an obstacle);
    reading back a run that already happened skips them.
    """
    problems = value_problems(raw)
    if problems:
        raise ScenarioError(origin, problems)
    try:
        top = _Top.model_validate(raw)
    except ValidationError as exc:
        raise ScenarioError(origin, pydantic_problems(exc, "", _Top)) from None

    if top.robot not in ROBOTS:
        problems.append(("robot", str(UnknownNameError("robot", top.robot, ROBOTS.names()))))
    if check_world and top.robot in ROBOTS:  # before the rates: a coarse step is often why they break
        problems.extend(step_problems(robot=top.robot, timestep=top.timestep, mujoco_plant=top.plant is Plant.mujoco))
    if not _whole(top.control_period / top.timestep):
        shorter = "; it is shorter than one physics step" if top.control_period < top.timestep else ""
        problems.append(("control_period", f"got {top.control_period}: must be a whole multiple of timestep "
                         f"({top.timestep}){shorter}"))
    if top.duration < top.control_period:
        problems.append(("duration", f"got {top.duration}: must be at least one control_period ({top.control_period} s)"))
    if top.record_period is not None and (not _whole(top.record_period / top.timestep)
                                          or top.record_period > top.duration):
        problems.append(("record_period", f"got {top.record_period}: must be a whole multiple of timestep "
                         f"({top.timestep}) and at most duration ({top.duration} s)"))
    inner_section = dict(top.inner_loop) if isinstance(top.inner_loop, dict) else top.inner_loop
    if isinstance(inner_section, dict) and "type" not in inner_section:  # e.g. --set inner_loop.rate=500 alone
        inner_section["type"] = "computed_torque"
    # the default: 1000 Hz, or every physics step where the step is longer than 1 ms
    inner_rate = min(INNER_RATE, 1.0 / top.timestep)
    if isinstance(inner_section, dict) and "rate" in inner_section:
        inner_rate = inner_section.pop("rate")
        problem = _rate_problem(inner_rate, top.timestep, top.control_period)
        if problem:
            problems.append(("inner_loop.rate", problem))
    elif not any(key == "control_period" for key, _ in problems):
        problem = _rate_problem(inner_rate, top.timestep, top.control_period)
        if problem:
            problems.append(("inner_loop.rate", f"{problem} (the default; set inner_loop.rate)"))

    task = _component(top.task, "task", TASKS, problems)
    if task is not None:  # what the task's parameters cannot be together (a shot's ball inside the goal)
        problems.extend((f"task.{key}" if key else "task", message) for key, message in task.params.problems())
    # a transient the scenario sets must leave samples to score; the default one (0.5 s) on a
    # shorter run scores the whole run instead (metrics._after_transient)
    if task is not None and "transient" in task.params.model_fields_set and task.params.transient >= top.duration:
        problems.append(("task.transient", f"got {task.params.transient}: must be shorter than duration "
                         f"({top.duration} s), or no sample is left to score"))
    controller = _component(top.controller, "controller", CONTROLLERS, problems)
    inner_loop = _component(inner_section, "inner_loop", INNER_LOOPS, problems)
    if inner_loop is not None:  # file paths in the inner loop's parameters: relative to the scenario file
        base = Path(origin).parent if not origin.startswith("<") else Path.cwd()
        try:
            inner_loop = Component(inner_loop.type, inner_loop.params.resolve_paths(base))
        except ValueError as exc:
            problems.append(("inner_loop.parameters", str(exc)))
            inner_loop = None
    if inner_loop is not None and top.robot in ROBOTS:
        problem = inner_loop.params.robot_problem(top.robot)
        if problem is not None:
            problems.append(("inner_loop", problem))
    if controller is not None and CONTROLLERS.get(controller.type).unavailable():
        problems.append(("controller.type", f"{controller.type!r}: {CONTROLLERS.get(controller.type).unavailable()}"))
    if controller is not None and task is not None:
        wanted = CONTROLLERS.get(controller.type).task_types
        if wanted is not None and task.type not in wanted:
            problems.append(("controller.type", f"{controller.type!r} works with task type {' or '.join(map(repr, wanted))}; "
                             f"this scenario's task is {task.type!r}"))
    if controller is not None and top.robot in ROBOTS:
        robot_cls = ROBOTS.get(top.robot)
        missing = (CONTROLLERS.get(controller.type).needs | controller.params.needs()) - robot_cls.abilities
        if missing:
            problems.append(("controller.type", f"{controller.type!r} needs a robot that can "
                             f"{' and '.join(sorted(m.replace('_', ' ') for m in missing))}; robot {top.robot!r} "
                             f"cannot ({robot_cls.description})"))
    if controller is not None and not (force or top.force):
        for condition in controller.params.violated_conditions():
            problems.append(
                ("controller", f"gains break the condition {condition} of {controller.type}; "
                 "fix the gains, or pass --force (force: true) to run them anyway")
            )
    if inner_loop is not None:
        needs_dynamics = INNER_LOOPS.get(inner_loop.type).needs_dynamics
        if top.plant is Plant.mujoco and not needs_dynamics:
            problems.append(("inner_loop.type", f"{inner_loop.type!r} only works with plant: kinematic"))
        missing = INNER_LOOPS.get(inner_loop.type).needs - (ROBOTS.get(top.robot).abilities if top.robot in ROBOTS
                                                            else frozenset())
        if top.plant is Plant.mujoco and top.robot in ROBOTS and missing:
            problems.append(("inner_loop.type", f"{inner_loop.type!r} needs a robot with a "
                             f"{' and '.join(sorted(m.replace('_', ' ') for m in missing))}; robot {top.robot!r} "
                             f"has none ({ROBOTS.get(top.robot).description})"))
        if top.plant is Plant.kinematic:
            inner_loop = Component("ideal", INNER_LOOPS.get("ideal").Params())

    limits = None
    wheel_torque = None
    try:
        spec = _Limits.model_validate(top.limits)
        robot_limits = ROBOTS.get(top.robot).default_limits if top.robot in ROBOTS else CommandLimits()
        limits = CommandLimits(
            v_max=spec.v_max or robot_limits.v_max,
            omega_max=spec.omega_max or robot_limits.omega_max,
            a_max=spec.a_max or robot_limits.a_max,
            alpha_max=spec.alpha_max or robot_limits.alpha_max,
            max_curvature=robot_limits.max_curvature,
            a_brake_max=spec.a_brake_max,
            a_reverse_max=spec.a_reverse_max,
            jerk_max=spec.jerk_max,
        )
        wheel_torque = spec.wheel_torque
    except ValidationError as exc:
        problems.extend(pydantic_problems(exc, "limits", _Limits))

    realism: dict[str, BaseModel] = {}
    for key, spec_cls in (("sensing", SensingSpec), ("actuators", ActuatorSpec), ("delay", DelaySpec),
                          ("surface", Surface), ("disturbances", Disturbances)):
        section = getattr(top, key)
        try:
            realism[key] = spec_cls.model_validate(section)
        except ValidationError as exc:
            problems.extend(pydantic_problems(exc, key, spec_cls))
    drive = None
    actuators = realism.get("actuators")
    if actuators is not None and top.robot in ROBOTS:
        defaults = ROBOTS.get(top.robot).drive_defaults
        found = drive_problems(actuators, top.robot, defaults)
        problems.extend(found)
        if not found:
            drive = resolve_drive(actuators, defaults)
    tyres = None
    try:
        tyre_spec = TyreSpec.model_validate(top.tyres)
        if top.robot in ROBOTS:
            tyres = resolve_tyres(tyre_spec, ROBOTS.get(top.robot).tyre_defaults)
            problems.extend(tyre_problems(tyres))
    except ValidationError as exc:
        problems.extend(pydantic_problems(exc, "tyres", TyreSpec))
    sensing = realism.get("sensing")
    if sensing is not None and sensing.enabled and top.robot in ROBOTS:
        robot_cls = ROBOTS.get(top.robot)
        if robot_cls.encoder_angles is Robot.encoder_angles:
            problems.append(("sensing.odometry", f"robot {top.robot!r} has no wheel encoders for odometry"))

    score: dict[str, Threshold] = {}
    task_metrics = TASKS.get(task.type).metrics if task is not None else None
    if task_metrics is not None and sensing is not None and sensing.enabled:
        task_metrics = (*task_metrics, *estimation_metrics(task_metrics))
    for metric_name, bound in top.score.items():
        key = f"score.{metric_name}"
        if metric_name in compute_time.NAMES_REFUSED_IN_SCORE:
            problems.append((key, f"{metric_name} is a wall-clock figure (the controller's compute time on the "
                                  "machine that runs it, not reproducible): compute-time figures are reported beside "
                                  "wall_time_s (result JSON key controller_time), never scored; remove this bound"))
            continue
        if metric_name not in METRICS:
            problems.append((key, str(UnknownNameError("metric", metric_name, METRICS.names()))))
            continue
        if task_metrics is not None and metric_name not in task_metrics:
            problems.append((key, f"task {task.type!r} does not report this metric; it reports: {', '.join(task_metrics)}"))
            continue
        if not isinstance(bound, dict) or not all(isinstance(k, str) for k in bound):
            problems.append((key, f"expected {{max: X}} or {{min: X}}, got {_describe(bound)}"))
            continue
        try:
            b = _Bound.model_validate(bound)
        except ValidationError as exc:
            problems.extend(pydantic_problems(exc, key, _Bound))
            continue
        if b.max is None and b.min is None:
            problems.append((key, "expected {max: X} or {min: X}, got an empty mapping"))
            continue
        score[metric_name] = Threshold(max=b.max, min=b.min)

    starts = top.start
    n_cases = TASKS.get(task.type).case_count(task.params) if task is not None else None
    if n_cases is not None and len(starts) != n_cases:
        if len(starts) == 1:
            starts = starts * n_cases  # one start pose for every case of the task (every shot)
        else:
            problems.append(("start", f"got {len(starts)} start poses: task {task.type!r} has {n_cases} cases; "
                             f"give one start pose (used for all) or {n_cases}"))

    if not problems and check_world:
        problems = world_problems(robot=top.robot, task=task, starts=starts, duration=top.duration,
                                  timestep=top.timestep, record_period=top.record_period, mujoco_plant=top.plant is Plant.mujoco)
    if problems:
        raise ScenarioError(origin, problems)
    return Scenario(
        name=top.name,
        description=top.description,
        tags=top.tags,
        robot=top.robot,
        plant=top.plant,
        duration=top.duration,
        timestep=top.timestep,
        control_period=top.control_period,
        starts=starts,
        task=task,
        controller=controller,
        inner_loop=inner_loop,
        limits=limits,
        wheel_torque=wheel_torque,
        score=score,
        source=origin,
        raw=raw,
        inner_rate=float(inner_rate),
        integrator=top.integrator,
        record_period=top.record_period,
        tyres=tyres,
        drive=drive,
        **realism,
    )
