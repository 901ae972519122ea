"""The lap comparison of README "The car-like robot": pure pursuit, Stanley and Kanayama on the
rounded-rectangle lap (car_lap_*), and the steering motor against the position servo on
car_line_tracking. Usage: python scripts/car_lap_table.py"""

from __future__ import annotations

import wmrsim

ROWS = ("rms_cross_track_error", "max_cross_track_error", "effort", "saturation_fraction")


def main() -> None:
    print("| scenario | robot | " + " | ".join(ROWS) + " |")
    print("|---|---|" + "---|" * len(ROWS))
    runs = [(f"car_lap_{c}", "carlike") for c in ("pure_pursuit", "stanley", "kanayama")]
    runs += [("car_line_tracking", "carlike"), ("car_line_tracking", "carlike_servo")]
    for name, robot in runs:
        result = wmrsim.run(wmrsim.load_scenario(name, overrides=[f"robot={robot}"]))
        m = result.metrics
        extra = f" (kinematic_deviation {m['kinematic_deviation']:.4f} m)" if name == "car_line_tracking" else ""
        print(f"| {name}{extra} | {robot} | " + " | ".join(f"{m[k]:.4g}" for k in ROWS) + " |", flush=True)


if __name__ == "__main__":
    main()
