"""Fuzz the scenario loader and the CLI: every call exits 0, 1 or 2 and never prints a traceback.

Hypothesis generates scenario documents from scratch, mutates the bundled scenarios (wrong types,
NaN, inf, huge and negative numbers, unknown keys, deep nesting, deleted keys), corrupts their
bytes (non-UTF-8, NUL, truncation) and generates ``--set`` arguments. Most go through
``wmrsim validate`` in-process; a sample runs 0.05 s of simulation with ``wmrsim run --json``,
whose output must then be strict JSON. Each robot and task family (the car, the skid-steer, the
goalkeeper) is also mutated on its own, its shots moved about the goal and the robot, and every
one of those validations must end within :data:`CALL_BOUND_S` (a bound on a hang, not a timing).
The profile is fixed (derandomized, explicit example counts), so CI sees the same documents on
every run.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import json
import math
import os
import re
import signal
from collections import Counter
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wmrsim import cli
from wmrsim.cli import main
from wmrsim.scenario import bundled_scenarios
from wmrsim.resources import scenario_dir

#: documents per kind; together at least 1000 documents, plus the --set calls. For a longer,
#: random search: WMRSIM_FUZZ_SCALE=5 WMRSIM_FUZZ_RANDOM=1 pytest tests/test_fuzz.py
_SCALE = int(os.environ.get("WMRSIM_FUZZ_SCALE", "1"))
EXAMPLES = {k: n * _SCALE for k, n in {"generated": 300, "mutated": 450, "bytes": 250, "set": 300, "run": 16,
                                        "family": 40, "shots": 60}.items()}
#: [s] longest one fuzzed `wmrsim validate` may take before it counts as a hang (the preflight is
#: bounded by compiles and one mj_forward per start, about 0.1 s here; a hang was minutes to forever)
CALL_BOUND_S = 30
_BASE = settings(derandomize=not os.environ.get("WMRSIM_FUZZ_RANDOM"), deadline=None, database=None,
                 print_blob=False, suppress_health_check=list(HealthCheck))


def _profile(kind: str) -> settings:
    """The fixed profile with the example count of ``kind``."""
    return settings(_BASE, max_examples=EXAMPLES[kind])

BUNDLED = {name: yaml.safe_load((scenario_dir() / f"{name}.yaml").read_text()) for name in bundled_scenarios()}
TEXTS = {name: (scenario_dir() / f"{name}.yaml").read_bytes() for name in bundled_scenarios()}
COUNTS: Counter[str] = Counter()


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path in a document (mappings and lists), containers included."""
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for key, value in node.items():
            out += _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            out += _paths(value, (*prefix, i))
    return out


KNOWN_KEYS = sorted({str(p[-1]) for doc in BUNDLED.values() for p in _paths(doc) if isinstance(p[-1], str)})
SPECIAL_FLOATS = [math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324, 1e-300, 1e-9, -1.0, -1e9, 1e9, 1e300, 1.7e308]
SPECIAL_INTS = [0, -1, 2**31, 2**63, -(2**63), 10**30, 10**400]
SPECIAL_TEXT = ["1e6", ".nan", ".inf", "-.inf", "yes", "no", "~", "null", "0x1F", "0o17", "1:30", "{", "[1,", "",
                "diffdrive", "mujoco", "kinematic", "pose", "polar_pose", "computed_torque", "line", "circle",
                "type", "max", "min", "\u00e9\u4e2d", "\x00", "\udcff"]

keys = st.one_of(st.sampled_from(KNOWN_KEYS), st.text(max_size=10), st.integers(-3, 3))
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6), st.sampled_from(SPECIAL_INTS),
    st.floats(), st.sampled_from(SPECIAL_FLOATS),
    st.text(max_size=12), st.sampled_from([t for t in SPECIAL_TEXT if t != "\udcff"]),
)
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(keys, inner, max_size=4),
                      max_leaves=10)


@pytest.fixture(autouse=True)
def _one_parser(monkeypatch: pytest.MonkeyPatch) -> None:
    """Build the argument parser once (argparse setup is most of an in-process call's time)."""
    monkeypatch.setattr(cli, "build_parser", functools.lru_cache(maxsize=1)(cli.build_parser))


def _call(capsys: pytest.CaptureFixture[str], argv: list[str], kind: str) -> tuple[int, str, str]:
    """Run the CLI in-process; check the exit code and that no traceback was printed."""
    COUNTS["calls"] += 1
    COUNTS[kind] += 1
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's usage errors
        code = exc.code
    out, err = capsys.readouterr()
    assert code in (0, 1, 2), (argv, code, err)
    assert "Traceback" not in out and "Traceback" not in err, (argv, err)
    if code == 2:
        assert err.strip(), f"exit 2 without a message: {argv}"
    return code, out, err


def _dump(doc: Any) -> str:
    return yaml.safe_dump(doc, allow_unicode=True, sort_keys=False)


def _get(doc: Any, path: tuple) -> Any:
    for part in path:
        doc = doc[part]
    return doc


def _set(doc: Any, path: tuple, value: Any) -> None:
    node = doc
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value


def _delete(doc: Any, path: tuple) -> None:
    node = doc
    for part in path[:-1]:
        node = node[part]
    del node[path[-1]]


MUTATIONS = ("replace", "replace", "number", "scale", "delete", "unknown key", "deep")


#: the bundled scenarios of each robot or task family that gets a fuzz test of its own
FAMILIES = {
    "car": sorted(name for name, doc in BUNDLED.items() if doc.get("robot") == "carlike"),
    "skid-steer": sorted(name for name, doc in BUNDLED.items() if doc.get("robot") == "skidsteer"),
    "goalkeeper": sorted(name for name, doc in BUNDLED.items() if str(doc["task"]["type"]).startswith("goalkeeper")),
}


@st.composite
def mutated(draw: st.DrawFn, *, most: int = 3, kinds: tuple[str, ...] = MUTATIONS,
            names: list[str] | None = None) -> Any:
    """A bundled scenario (one of ``names``: default all) with 1 to ``most`` mutations of the given kinds."""
    doc = copy.deepcopy(BUNDLED[draw(st.sampled_from(names or sorted(BUNDLED)))])
    for _ in range(draw(st.integers(1, most))):
        paths = _paths(doc)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        kind = draw(st.sampled_from(kinds))
        if kind == "replace":
            _set(doc, path, draw(values))
        elif kind == "number":
            _set(doc, path, draw(st.sampled_from(SPECIAL_FLOATS + SPECIAL_INTS)))
        elif kind == "scale":  # a plausible but different number: other gains, poses, limits
            old = _get(doc, path)
            if isinstance(old, (int, float)) and not isinstance(old, bool) and abs(old) < 1e300:
                _set(doc, path, old * draw(st.sampled_from([-1.0, 0.0, 0.5, 2.0, 10.0, 1e3])))
        elif kind == "delete":
            _delete(doc, path)
        elif kind == "unknown key":
            parent = doc
            for part in path[:-1]:
                parent = parent[part]
            if isinstance(parent, dict):
                parent[draw(st.text(min_size=1, max_size=8))] = draw(scalars)
        else:
            nested: Any = draw(scalars)
            for _ in range(draw(st.integers(20, 200))):
                nested = [nested]
            _set(doc, path, nested)
    return doc


@st.composite
def corrupted(draw: st.DrawFn) -> bytes:
    """Raw bytes: random ones, or a bundled file with bytes replaced, inserted or cut off."""
    if draw(st.booleans()):
        return draw(st.binary(max_size=300))
    data = bytearray(TEXTS[draw(st.sampled_from(sorted(TEXTS)))])
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(data)))
        kind = draw(st.sampled_from(["insert", "replace", "truncate"]))
        byte = draw(st.sampled_from([b"\xff", b"\xfe", b"\x00", b"\x80", b"\xc3", b"\t", b"{", b":", b"\x1b"]))
        if kind == "insert":
            data[at:at] = byte
        elif kind == "replace" and at < len(data):
            data[at] = byte[0]
        else:
            del data[at:]
    return bytes(data)


def _set_args() -> st.SearchStrategy[list[str]]:
    paths = sorted({".".join(map(str, p)) for doc in BUNDLED.values() for p in _paths(doc)})
    path = st.one_of(st.sampled_from(paths), st.text(max_size=12), st.sampled_from(["", ".", "start.9", "a..b"]))
    text = st.one_of(st.text(max_size=20), st.sampled_from(SPECIAL_TEXT),
                     scalars.map(lambda v: yaml.safe_dump(v, default_flow_style=True).strip()),
                     values.map(lambda v: yaml.safe_dump(v, default_flow_style=True).replace("\n", " ")))
    one = st.one_of(st.tuples(path, text).map(lambda pt: f"{pt[0]}={pt[1]}"), st.text(max_size=10))
    return st.lists(one, min_size=1, max_size=3)


def test_fuzz_generated_documents(tmp_path, capsys):
    path = tmp_path / "doc.yaml"

    @_profile("generated")
    @given(doc=st.one_of(st.dictionaries(keys, values, max_size=10), values))
    def check(doc: Any) -> None:
        path.write_text(_dump(doc), encoding="utf-8", errors="surrogateescape")
        code, _, _ = _call(capsys, ["validate", str(path)], "generated")
        assert code in (0, 2)

    check()
    assert COUNTS["generated"] >= EXAMPLES["generated"]


def test_fuzz_mutated_bundled_scenarios(tmp_path, capsys):
    path = tmp_path / "mutated.yaml"

    @_profile("mutated")
    @given(doc=mutated())
    def check(doc: Any) -> None:
        path.write_text(_dump(doc), encoding="utf-8", errors="surrogateescape")
        code, _, _ = _call(capsys, ["validate", str(path)], "mutated")
        COUNTS[f"mutated exit {code}"] += 1

    check()
    assert COUNTS["mutated"] >= EXAMPLES["mutated"]
    assert COUNTS["mutated exit 0"] > 0 and COUNTS["mutated exit 2"] > 0  # both outcomes were exercised


def test_fuzz_corrupted_bytes(tmp_path, capsys):
    path = tmp_path / "corrupt.yaml"

    @_profile("bytes")
    @given(data=corrupted())
    def check(data: bytes) -> None:
        path.write_bytes(data)
        _call(capsys, ["validate", str(path)], "bytes")
        (tmp_path / "rows.jsonl").write_bytes(data)
        _call(capsys, ["sweep", "summarize", str(tmp_path / "rows.jsonl")], "summarize")

    check()
    assert COUNTS["bytes"] >= EXAMPLES["bytes"]


def test_fuzz_set_arguments(capsys):
    @_profile("set")
    @given(name=st.sampled_from(sorted(BUNDLED)), overrides=_set_args())
    def check(name: str, overrides: list[str]) -> None:
        argv = ["validate", name]
        for item in overrides:
            argv += ["--set", item]
        _call(capsys, argv, "set")

    check()
    assert COUNTS["set"] >= EXAMPLES["set"]


def test_fuzz_short_runs_print_strict_json(tmp_path, capsys):
    path = tmp_path / "run.yaml"

    @_profile("run")
    @given(doc=mutated(most=2, kinds=("scale", "scale", "scale", "number")))
    def check(doc: Any) -> None:
        path.write_text(_dump(doc), encoding="utf-8", errors="surrogateescape")
        code, out, _ = _call(capsys, ["run", str(path), "--json", "--set", "duration=0.05",
                                      "--set", "task.transient=0"], "run")
        COUNTS[f"run exit {code}"] += 1
        if code in (0, 1):
            def refuse(constant: str) -> None:
                raise AssertionError(f"{constant} in the result JSON")

            data = json.loads(out, parse_constant=refuse)
            assert data["cases"] and all(c["status"] in ("ok", "diverged") for c in data["cases"])

    check()
    assert COUNTS["run"] >= EXAMPLES["run"]
    assert COUNTS["run exit 0"] + COUNTS["run exit 1"] > 0  # some of them really ran


@contextlib.contextmanager
def _bounded(seconds: int, what: Any):
    """Fail (not hang) when the block runs past ``seconds`` (SIGALRM; where there is none, no bound)."""
    if not hasattr(signal, "SIGALRM"):
        yield
        return

    def hang(signum: int, frame: Any) -> None:
        raise AssertionError(f"still running after {seconds} s (a hang): {what}")

    previous = signal.signal(signal.SIGALRM, hang)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_fuzz_each_family_validates_within_a_bound(family, tmp_path, capsys):
    """The car's, the skid-steer's and the goalkeeper's documents, mutated: each validation exits 0 or
    2 within CALL_BOUND_S (a car circle of radius 1e9 m once hung the preflight, drawing its path
    5 cm apart: 1e11 marker capsules)."""
    assert len(FAMILIES[family]) >= 3, FAMILIES
    path = tmp_path / f"{family}.yaml"

    @_profile("family")
    @given(doc=mutated(names=FAMILIES[family], kinds=("number", "scale", "scale", "replace", "delete")))
    def check(doc: Any) -> None:
        path.write_text(_dump(doc), encoding="utf-8", errors="surrogateescape")
        with _bounded(CALL_BOUND_S, _dump(doc)[:2000]):
            code, _, _ = _call(capsys, ["validate", str(path)], family)
        assert code in (0, 2)
        COUNTS[f"{family} exit {code}"] += 1

    check()
    assert COUNTS[family] >= EXAMPLES["family"]
    assert COUNTS[f"{family} exit 0"] > 0 and COUNTS[f"{family} exit 2"] > 0  # both outcomes were exercised


def test_fuzz_goalkeeper_shots_start_in_the_field_and_off_the_robot(capsys):
    """Shots moved about the goal and the keeper: a document that validates has every ball in the field,
    and one refused names a shot by its key (never the start pose, and never a traceback)."""
    from wmrsim.field import GoalFrame, GoalSpec

    doc = BUNDLED["goalkeeper_shots"]
    goal, radius, n = GoalSpec(**doc["task"]["goal"]), doc["task"]["ball"]["radius"], len(doc["task"]["shots"])
    point = st.tuples(st.floats(-1.0, 2.5), st.floats(-2.0, 2.0)).map(lambda p: [round(p[0], 3), round(p[1], 3)])

    @_profile("shots")
    @given(moves=st.dictionaries(st.integers(0, n - 1), point, min_size=1, max_size=3))
    def check(moves: dict[int, list[float]]) -> None:
        argv = ["validate", "goalkeeper_shots"]
        for i, xy in moves.items():
            argv += ["--set", f"task.shots.{i}.from={xy}"]
        with _bounded(CALL_BOUND_S, argv):
            code, _, err = _call(capsys, argv, "shots")
        depths = {i: float(GoalFrame.of(goal).to_goal(xy)[0]) for i, xy in moves.items()}
        if code == 0:
            assert all(depth > radius for depth in depths.values()), (moves, depths)
        else:
            assert code == 2
            blamed = {int(k) for k in re.findall(r"task\.shots\.(\d+)\.(?:from|to): shot \1\b", err)}
            assert blamed and blamed <= set(moves), (moves, err)
            assert {i for i, depth in depths.items() if depth <= radius} <= blamed, (moves, err)
            assert ": start" not in err, err
        COUNTS[f"shots exit {code}"] += 1

    check()
    assert COUNTS["shots"] >= EXAMPLES["shots"]
    assert COUNTS["shots exit 0"] > 0 and COUNTS["shots exit 2"] > 0


def test_zz_fuzz_counts():
    """Documents and calls of the fuzz tests above (printed with ``pytest -s``)."""
    documents = sum(COUNTS[k] for k in ("generated", "mutated", "bytes", "run", *FAMILIES, "shots"))
    print(f"\nfuzz: {documents} documents, {COUNTS['set']} --set calls, {COUNTS['calls']} CLI calls; "
          + ", ".join(f"{k}: {v}" for k, v in sorted(COUNTS.items())))
    if COUNTS["generated"]:  # the whole module ran
        assert documents >= 1000
