"""Checks of a scenario's world made before any case runs, so that nothing runs half-way.

- The recording fits in memory: a case keeps one row per physics step (``Trajectory``), and a
  MuJoCo case also runs its kinematic twin, so a case needs about
  ``rows x (columns x 8 B + 1 B) x plants`` bytes. Above :data:`MAX_RECORDING_BYTES` it is refused.
- The physics step resolves the robot's stiffest soft constraint (a tyre contact, a joint limit, an
  equality): MuJoCo needs at least two steps per ``solref`` time constant (its XML reference: keep
  timeconst at least twice the timestep; below that its ``refsafe`` flag stiffens the constraint to
  two steps without a word), so a coarser step is refused on the MuJoCo plant with the limit
  (:func:`step_problems`; the kinematic plant has no contacts and may step coarsely).
- No start pose puts the robot inside an obstacle: the robot is placed at each start in the
  compiled world, ``mj_forward`` runs collision detection, and a contact between a robot geom and
  a world geom deeper than :data:`PENETRATION_TOLERANCE` is refused. The wheels (and a caster)
  resting on the floor plane are the normal contacts and are not counted. MuJoCo would otherwise
  push the robot out with a large constraint force in the first steps and score a case that
  never started where it says.
- No case's free body (a shot's ball) starts inside the robot at that case's start.

Every check is bounded, and none simulates: the bound is one compile of the robot's world (cached
per robot) and one of the task's world (cached per robot and task; its drawn path has at most
``tasks.base.MAX_DRAWN_POINTS`` marker capsules, so a path a million metres long compiles as fast as
a short one; each compile runs one ``mj_forward``), then one ``mj_forward`` per start pose and one per
case with a free body, and not a single ``mj_step``. The rest is arithmetic on the model's arrays
(one pass over its geoms, joints and equalities). So the time is that of the compiles (each once: 10-100 ms) plus under a millisecond per
start and per shot, whatever the numbers in the document say (a parking scenario with 1000 start
poses loads in 0.4 s on a 2-core machine).

The compiled world depends only on the robot and the task, so it is built once per (robot, task)
and reused for every start (a sweep over starts or gains builds it once).
"""

from __future__ import annotations

import functools
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco

from wmrsim.kinematics import Pose
from wmrsim.trajectory import BASE_COLUMNS

#: largest recording [bytes] one case may need (both plants of a MuJoCo case together)
MAX_RECORDING_BYTES = 2 * 1024**3
#: deepest penetration [m] of a robot geom into a world geom accepted at a start pose
PENETRATION_TOLERANCE = 1e-3
#: farthest start [m] from the origin in x or y: float64 still resolves 1e-10 m there. (MuJoCo
#: silently resets a state whose qpos exceeds mjMAXVAL = 1e10, and the case would run from qpos0.)
MAX_START_COORDINATE = 1e6

_CACHE_SIZE = 16
_worlds: OrderedDict[tuple[str, str, str], "_Probe"] = OrderedDict()


@dataclass
class _Probe:
    """A compiled world and the facts the checks need."""

    model: mujoco.MjModel
    robot: Any
    robot_root: int
    #: body ids of the task's free bodies (a ball), and a task instance to ask where each case's start
    free_bodies: tuple[int, ...] = ()
    task: Any = None


def _probe(robot_name: str, task: Any) -> _Probe:
    from wmrsim.robots import ROBOTS
    from wmrsim.tasks import TASKS
    from wmrsim.world import build_world

    key = (robot_name, task.type, repr(task.params))
    if key in _worlds:
        _worlds.move_to_end(key)
        return _worlds[key]
    robot = ROBOTS.get(robot_name)()
    task_obj = TASKS.get(task.type)(task.params)
    world = build_world(robot, Pose(0.0, 0.0, 0.0), timestep=0.001, decorate=task_obj.decorate)
    probe = _Probe(world.model, robot, int(world.model.body_rootid[robot.base_body_id]),
                   tuple(world.model.body(name).id for name in task_obj.free_bodies), task_obj)
    _worlds[key] = probe
    if len(_worlds) > _CACHE_SIZE:
        _worlds.popitem(last=False)
    return probe


def _size(n_bytes: float) -> str:
    for unit, scale in (("TiB", 1024**4), ("GiB", 1024**3), ("MiB", 1024**2)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.3g} {unit}"
    return f"{n_bytes:.0f} B"


def _free_bodies_on_the_robot(probe: _Probe, task: Any, starts: Sequence[Pose], data: mujoco.MjData,
                              placed: Sequence[bool]) -> list[tuple[str, str]]:
    """A case whose free body (a shot's ball) starts inside the robot at that case's start pose,
    blamed on the case's key (``Task.free_body_start_key``), once per case; a start too far out to
    place (``placed`` False: refused on its own) is skipped."""
    model, task_obj = probe.model, probe.task
    if not probe.free_bodies or task_obj is None or task_obj.free_body_start_key is None:
        return []
    problems = []
    for i, start in enumerate(starts):
        if not placed[i]:
            continue
        case = task_obj.for_case(i)
        far = {name: xy for name, xy in case.free_body_starts().items() if max(map(abs, xy)) > MAX_START_COORDINATE}
        if far:
            label = case.case_label
            problems.append((task_obj.free_body_start_key.format(case=i),
                             f"{task_obj.case_noun or 'case'} {i}{f' ({label!r})' if label else ''}: the "
                             f"{' and '.join(far)} starts at {[list(v) for v in far.values()][0]}: x and y must be "
                             f"within {MAX_START_COORDINATE:g} m of the origin"))
            continue
        mujoco.mj_resetData(model, data)
        probe.robot.set_pose(data, start)
        for name, (x, y) in case.free_body_starts().items():
            adr = model.jnt_qposadr[model.body_jntadr[model.body(name).id]]
            data.qpos[adr : adr + 2] = (x, y)
        mujoco.mj_forward(model, data)
        deepest = 0.0
        for contact in data.contact[: data.ncon]:
            bodies = {int(model.geom_bodyid[contact.geom1]), int(model.geom_bodyid[contact.geom2])}
            roots = {int(model.body_rootid[b]) for b in bodies}
            if bodies & set(probe.free_bodies) and probe.robot_root in roots:
                deepest = max(deepest, -float(contact.dist))
        if deepest > PENETRATION_TOLERANCE:
            label = case.case_label
            where = dict(case.free_body_starts())
            problems.append((task_obj.free_body_start_key.format(case=i),
                             f"{task_obj.case_noun or 'case'} {i}{f' ({label!r})' if label else ''}: the "
                             f"{' and '.join(where)} starts at {[list(v) for v in where.values()][0]}, inside the "
                             f"robot at its start {list(start)} (by {1000 * deepest:.0f} mm); move the shot or the start"))
    return problems


@functools.lru_cache(maxsize=None)
def stiffest_constraint(robot_name: str) -> tuple[float, str] | None:
    """(time constant [s], what) of the robot's stiffest soft constraint: its geoms' contacts, its
    joints' limits and its equality constraints (``solref`` time constants; MuJoCo's ``refsafe``
    raises any below two physics steps to two steps). From the robot's own world, compiled once per
    robot (a task's geoms are not the robot's, and add no equality)."""
    from wmrsim.robots import ROBOTS
    from wmrsim.world import build_world

    robot = ROBOTS.get(robot_name)()
    model = build_world(robot, Pose(0.0, 0.0, 0.0), timestep=0.001).model
    root = int(model.body_rootid[robot.base_body_id])
    found: list[tuple[float, str]] = []
    for g in range(model.ngeom):
        if model.body_rootid[model.geom_bodyid[g]] == root and (model.geom_contype[g] or model.geom_conaffinity[g]):
            found.append((float(model.geom_solref[g, 0]), f"contact of geom {model.geom(g).name!r}"))
    for j in range(model.njnt):
        if model.body_rootid[model.jnt_bodyid[j]] == root and model.jnt_limited[j]:
            found.append((float(model.jnt_solref[j, 0]), f"limit of joint {model.joint(j).name!r}"))
    for e in range(model.neq):
        found.append((float(model.eq_solref[e, 0]), f"equality constraint {model.equality(e).name or e!r}"))
    found = [f for f in found if f[0] > 0.0]  # a negative solref[0] is a stiffness, not a time constant
    return min(found) if found else None


def step_problems(*, robot: str, timestep: float, mujoco_plant: bool) -> list[tuple[str, str]]:
    """(``timestep``, message) when the physics step is too coarse for the robot on the MuJoCo plant:
    over half its stiffest constraint time constant (:func:`stiffest_constraint`). Needs only the
    robot, so the scenario loader reports it beside any other problem (``--set timestep=0.5`` also
    breaks the control period's whole multiple)."""
    if not mujoco_plant:
        return []
    try:
        stiffest = stiffest_constraint(robot)
    except ValueError:  # MuJoCo's compiler refuses the robot: world_problems reports it with the task
        return []
    if stiffest is None or timestep <= stiffest[0] / 2.0:
        return []
    timeconst, what = stiffest
    return [("timestep", f"got {timestep:g} s: the robot's {what} has a time constant of {timeconst:g} s, and "
             f"MuJoCo needs at least two physics steps of it (above {timeconst / 2:g} s it stiffens the constraint "
             f"to 2 steps, which changes the robot's physics); use a timestep of at most {timeconst / 2:g} s")]


def recording_bytes(*, duration: float, timestep: float, nq: int, nu: int, mujoco_plant: bool,
                    record_period: float | None = None) -> float:
    """Estimated memory [bytes] of one case's recording (``Trajectory.allocate``), twin included:
    one row per ``record_period`` [s] (None: per physics step)."""
    rows = duration / (record_period or timestep) + (1 if record_period is None else 2)
    columns = len(BASE_COLUMNS) + 2 * nu + nq  # base columns, inputs, joint rates, qpos
    return rows * (8 * columns + 1) * (2 if mujoco_plant else 1)


def world_problems(*, robot: str, task: Any, starts: Sequence[Pose], duration: float, timestep: float,
                   mujoco_plant: bool, record_period: float | None = None) -> list[tuple[str, str]]:
    """(key path, message) for a recording too large for memory, for starts inside an obstacle and
    for a free body (a ball) inside the robot at its case's start. Bounded: one compile of the task's
    world (cached) and one ``mj_forward`` per start and per case with a free body (module docstring).
    The physics step is checked apart, by :func:`step_problems`."""
    try:
        probe = _probe(robot, task)
    except ValueError as exc:  # MuJoCo's compiler refuses the world the task built
        return [("task", f"cannot build the world for this task: {exc}")]
    model = probe.model
    problems: list[tuple[str, str]] = []
    need = recording_bytes(duration=duration, timestep=timestep, nq=model.nq, nu=model.nu, mujoco_plant=mujoco_plant,
                           record_period=record_period)
    if need > MAX_RECORDING_BYTES:
        rows = duration / (record_period or timestep) + 1
        problems.append(("duration", f"got {duration} s at timestep {timestep} s: the recording of one case "
                         f"({rows:.3g} rows) would need {_size(need)} of memory, more than the limit of "
                         f"{_size(MAX_RECORDING_BYTES)}; shorten duration, or record fewer rows with "
                         f"record_period (e.g. {max(timestep, duration / 1e6):.3g} s)"))
    data = mujoco.MjData(model)
    placed = [max(abs(start.x), abs(start.y)) <= MAX_START_COORDINATE for start in starts]
    problems += _free_bodies_on_the_robot(probe, task, starts, data, placed)
    # one pose for every case (a task's own cases, e.g. the shots, share the scenario's one start):
    # checked once and blamed on `start`, not once per case on keys the file does not have
    shared = len(starts) > 1 and len(set(starts)) == 1
    for i, start in enumerate(starts[:1] if shared else starts):
        key = f"start.{i}" if len(starts) > 1 and not shared else "start"
        case = "every case" if shared else f"case {i}"
        if not placed[i]:
            problems.append((key, f"{case} starts at {list(start)}: x and y must be within "
                             f"{MAX_START_COORDINATE:g} m of the origin"))
            continue
        probe.robot.set_pose(data, start)
        mujoco.mj_forward(model, data)
        worst: dict[str, tuple[float, str]] = {}
        for contact in data.contact[: data.ncon]:
            pair = (int(contact.geom1), int(contact.geom2))
            mine = [model.body_rootid[model.geom_bodyid[g]] == probe.robot_root for g in pair]
            if mine[0] == mine[1]:
                continue
            robot_geom, other = (pair[0], pair[1]) if mine[0] else (pair[1], pair[0])
            if model.geom_type[other] == mujoco.mjtGeom.mjGEOM_PLANE:
                continue  # wheels and caster on the floor
            if model.geom_bodyid[other] in probe.free_bodies:
                continue  # a ball: checked case by case, blaming the shot (_free_bodies_on_the_robot)
            depth = -float(contact.dist)
            other_name = model.geom(other).name or f"geom {other}"
            if depth > PENETRATION_TOLERANCE and depth > worst.get(other_name, (0.0, ""))[0]:
                worst[other_name] = (depth, model.geom(robot_geom).name)
        for other_name, (depth, robot_geom) in worst.items():
            problems.append((key, f"{case} starts at {list(start)} with the robot inside {other_name!r}: "
                             f"{robot_geom!r} penetrates it by {1000 * depth:.1f} mm (tolerance "
                             f"{1000 * PENETRATION_TOLERANCE:g} mm); move the start out of the obstacle"))
    return problems
