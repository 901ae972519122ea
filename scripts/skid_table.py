"""The skid-steer table: every skid_* scenario under the diff-drive and the ICR kinematic model, with
computed torque (plain and with the friction term, Kozlowski & Pazderski 2004) and the wheel-speed PI.

    MUJOCO_GL=egl python scripts/skid_table.py [--workers 2] [SCENARIO ...]

Prints one markdown row per (scenario, configuration): the scenario's headline error (RMS position
error after the transient for tracking, final position and heading error for parking and turns),
effort [N^2 m^2 s], max_lateral_slip [m/s] and whether the scenario's score passed. The scenario's
own configuration (robot skidsteer, its inner loop) is the "best" one; the others are overrides.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

import wmrsim
from wmrsim.scenario import bundled_scenarios

MODELS = {"diff-drive": "skidsteer_diffdrive_model", "ICR": "skidsteer"}
LOOPS = {
    "CT": "{type: computed_torque}",
    "CT+friction": "{type: computed_torque_friction}",
    "PID": "{type: pid, k_p: 4.0, k_i: 40.0}",
}


def row(job: tuple[str, str, str]) -> str:
    name, model, loop = job
    scenario = wmrsim.load_scenario(name, overrides=[f"robot={MODELS[model]}", f"inner_loop={LOOPS[loop]}"])
    m = wmrsim.run(scenario).to_dict()
    metrics = m["metrics"]
    if scenario.task.type == "tracking":
        head = f"rms_position_error {metrics['rms_position_error']:.4f} m"
    else:
        head = (f"final_position_error {metrics['final_position_error']:.4f} m, "
                f"final_heading_error {metrics['final_heading_error']:.4f} rad")
    return (f"| {name} | {model} | {loop} | {head} | {metrics['effort']:.1f} | "
            f"{metrics['max_lateral_slip']:.4f} | {'pass' if m['passed'] else 'FAIL'} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="*", help="default: every bundled skid_* scenario")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--only", nargs="*", metavar="MODEL:LOOP",
                        help="configurations to run, e.g. ICR:PID diff-drive:CT (default: all six)")
    args = parser.parse_args()
    names = args.scenarios or [n for n in bundled_scenarios() if n.startswith("skid_")]
    configs = [tuple(c.split(":")) for c in args.only] if args.only else [(m, lp) for m in MODELS for lp in LOOPS]
    jobs = [(n, model, loop) for n in names for model, loop in configs]
    print("| scenario | kinematic model | inner loop | error | effort | max_lateral_slip | score |")
    print("|---|---|---|---|---|---|---|")
    with ProcessPoolExecutor(args.workers) as pool:
        for line in pool.map(row, jobs):
            print(line, flush=True)


if __name__ == "__main__":
    main()
