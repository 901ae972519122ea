"""The recorded trajectory of one case: plain arrays, one row per physics step (plus the last state),
or per ``record_period`` with the figures that need every step accumulated apart (:func:`accumulate`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

BASE_COLUMNS = ("t", "x", "y", "theta", "v", "omega", "v_cmd", "omega_cmd", "lateral_velocity")

#: indices into ``Trajectory.totals``: what a decimated recording still counts at every physics step
STEPS, SATURATED_STEPS, PEAK_INPUT, SQUARED_INPUTS, ABS_POWER, LATERAL_AFTER, LATERAL, AFTER, STEP = range(9)


def accumulate(totals, t, transient, saturated, tau, rates, lateral):
    """Count one physics step at time t [s] into ``totals`` (indices above): its saturation, the largest
    |input| [N m], sum tau^2 and sum |tau * rate| (for effort and energy), the largest |lateral
    velocity| [m/s] from ``transient`` [s] on and over all. Plain loops: the Python path calls it as it
    is, the compiled kernel (``wmrsim.compiled``) compiles it."""
    totals[STEPS] += 1.0
    if saturated:
        totals[SATURATED_STEPS] += 1.0
    squares = power = 0.0
    for k in range(len(tau)):
        if abs(tau[k]) > totals[PEAK_INPUT]:
            totals[PEAK_INPUT] = abs(tau[k])
        squares += tau[k] * tau[k]
        power += abs(tau[k] * rates[k])
    totals[SQUARED_INPUTS] += squares
    totals[ABS_POWER] += power
    if abs(lateral) > totals[LATERAL]:
        totals[LATERAL] = abs(lateral)
    if t >= transient:
        totals[AFTER] = 1.0
        if abs(lateral) > totals[LATERAL_AFTER]:
            totals[LATERAL_AFTER] = abs(lateral)


@dataclass
class Trajectory:
    """Arrays over time (SI units). ``inputs`` and ``joint_rates`` are (n, nu) in actuator order.

    ``qpos`` is MuJoCo's full generalized position (n, nq), for replay and rendering.
    ``saturated`` is True at a step where any input was clipped to its limit. ``kinematic`` holds the
    (x, y) path [m] of the same case on the kinematic plant, for ``kinematic_deviation``. ``dt`` [s] is
    the rows' spacing: the physics step, or the ``record_period`` of a decimated recording, whose
    ``totals`` (:func:`accumulate`; None when every step is a row) the every-step metrics read.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    v_cmd: np.ndarray
    omega_cmd: np.ndarray
    lateral_velocity: np.ndarray
    inputs: np.ndarray
    joint_rates: np.ndarray
    saturated: np.ndarray
    qpos: np.ndarray
    input_names: tuple[str, ...]
    input_limits: np.ndarray
    dt: float
    kinematic: np.ndarray | None = None
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    totals: np.ndarray | None = None

    @classmethod
    def allocate(cls, n: int, *, nq: int, input_names: tuple[str, ...], input_limits: np.ndarray, dt: float) -> "Trajectory":
        nu = len(input_names)
        arrays = {name: np.zeros(n) for name in BASE_COLUMNS}
        return cls(
            **arrays,
            inputs=np.zeros((n, nu)),
            joint_rates=np.zeros((n, nu)),
            saturated=np.zeros(n, dtype=bool),
            qpos=np.zeros((n, nq)),
            input_names=input_names,
            input_limits=input_limits,
            dt=dt,
        )

    def truncate(self, n: int) -> None:
        """Keep the first n rows (a diverged case stops early)."""
        for name in (*BASE_COLUMNS, "inputs", "joint_rates", "saturated", "qpos"):
            setattr(self, name, getattr(self, name)[:n])
        self.extra = {k: v[:n] for k, v in self.extra.items()}

    def __len__(self) -> int:
        return len(self.t)

    def columns(self) -> dict[str, np.ndarray]:
        """Name -> column, in CSV order: the base columns, then tau_<input>, rate_<input>, extras."""
        cols = {name: getattr(self, name) for name in BASE_COLUMNS}
        for i, name in enumerate(self.input_names):
            cols[f"tau_{name}"] = self.inputs[:, i]
        for i, name in enumerate(self.input_names):
            cols[f"rate_{name}"] = self.joint_rates[:, i]
        cols.update(self.extra)
        return cols

    def write_csv(self, path: Path) -> None:
        cols = self.columns()
        table = np.column_stack(list(cols.values()))
        np.savetxt(path, table, delimiter=",", header=",".join(cols), comments="", fmt="%.9g")

    def write_npz(self, path: Path) -> None:
        """Every array, the input names and limits and dt, in one ``numpy.savez_compressed`` file.

        ``qpos`` makes the file a full replay of the case (``render.py``); :meth:`read_npz` reads it.
        """
        arrays = {name: getattr(self, name) for name in (*BASE_COLUMNS, "inputs", "joint_rates", "saturated", "qpos")}
        arrays.update({f"extra_{k}": v for k, v in self.extra.items()})
        if self.kinematic is not None:
            arrays["kinematic"] = self.kinematic
        np.savez_compressed(path, input_names=np.array(self.input_names, dtype=str),
                            input_limits=self.input_limits, dt=np.array(self.dt), **arrays)

    @classmethod
    def read_npz(cls, path: Path) -> "Trajectory":
        """The trajectory that :meth:`write_npz` wrote (raises KeyError naming a missing array)."""
        with np.load(path, allow_pickle=False) as f:
            fields = {name: f[name] for name in (*BASE_COLUMNS, "inputs", "joint_rates", "saturated", "qpos")}
            return cls(
                **fields,
                input_names=tuple(str(n) for n in f["input_names"]),
                input_limits=f["input_limits"],
                dt=float(f["dt"]),
                kinematic=f["kinematic"] if "kinematic" in f.files else None,
                extra={k.removeprefix("extra_"): f[k] for k in f.files if k.startswith("extra_")},
            )
