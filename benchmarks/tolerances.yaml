# Tolerances of `wmrsim bench`: a metric regresses when it is worse than the baseline by more than
# abs + rel * |baseline| ("worse" follows the metric's direction; a metric with no better direction
# regresses when it moves either way; abs is in the metric's unit).
# Precedence: built-in default <- default <- metrics.M <- scenarios.S.M; a level may set rel, abs or both.
#
# Set from the measured noise (benchmarks/NOISE.md, benchmarks/noise.json, made by
# `python scripts/bench_noise.py`; tests/test_bench.py checks that every measured difference stays
# under a tenth of its tolerance):
# - reruns of the same tree, 1 against 2 workers, editable against non-editable installs and
#   Python 3.11 (numpy 2.4.6) against 3.12 (numpy 2.5.5) gave bit-identical metrics (Python 3.10
#   cannot install mujoco 4, see NOISE.md); the only differences came from the committed baseline,
#   made by an earlier tree of the same code (floating-point operations in another order): at most
#   3e-8 relative on values above 1e-10, 6e-6 on the smallest physical value (rms_v_tracking_error
#   4.8e-13 m/s on wall_following), and up to 90 % on values that are round-off themselves (a robot
#   driving straight has omega = 0 up to ~1e-11 rad/s).
#
# rel = 1e-3 for every metric: 170 times the largest relative change measured on a value that is
# not round-off (6e-6), which leaves room for platforms that could not be measured here (another CPU
# or MuJoCo build), while a change of a controller or inner loop by 0.1 % of a metric is still
# reported; "1.5x worse" (50 %) is far outside.
#
# abs is a floor below which changes are not regressions; `basis` says what it is sized to:
#   round-off:  at least 100 times the largest absolute difference measured on that metric, and
#               below every baseline value that is not round-off itself (test_bench.py checks both);
#   resolution: a stated physical resolution, for metrics whose baseline is round-off in some cases
#               (a parked robot's final error of 1e-13 m): a change below it means nothing physically;
#   quantum:    the metric's own step (one control period, one physics step).
# The floors of today's file were up to 1e8 times some baselines (rms_v_tracking_error could grow
# 6000x unflagged); none is above a physical baseline value now.
default: {rel: 1.0e-3, abs: 1.0e-12}
metrics:
  # m; resolution: a micrometre, far below wheel-odometry or motion-capture resolution; the parked
  # robots end 1e-13 m from the goal (round-off), every other case 8e-5 m or more
  final_position_error: {abs: 1.0e-6, basis: resolution}
  # rad; resolution: 1e-7 rad (6e-6 degrees), below any heading sensor; the parked robots end at
  # 1e-14..8e-9 rad (round-off and the exponential tail), the open-loop exercise at 1.1e-6 rad and
  # parking_samson at 4e-6 rad, which this floor still resolves (1e-5 rad would not)
  final_heading_error: {abs: 1.0e-7, basis: resolution}
  # s; quantum: one control period (10 ms), the time step of the commands; measured noise 0
  settling_time: {abs: 0.01, basis: quantum}
  time_to_track: {abs: 0.01, basis: quantum}
  # -; quantum: one saturated physics step of a 10 s run at 1 ms; measured noise 0; many baselines are 0
  saturation_fraction: {abs: 1.0e-4, basis: quantum}
  # m; round-off: measured at most 9e-16 m; smallest baseline 3.8e-5 m
  rms_cross_track_error: {abs: 1.0e-12, basis: round-off}
  max_cross_track_error: {abs: 1.0e-12, basis: round-off}
  # m/s; round-off: measured at most 6e-15 m/s (on a value of 3.4e-5) and 1e-17 m/s on the smallest
  # values; computed torque with the robot's own model tracks speed to 4.8e-13..4.4e-10 m/s, which are
  # physical (they move by 3e-8 relative at most), so the floor sits below them
  rms_v_tracking_error: {abs: 1.0e-14, basis: round-off}
  # rad/s and m/s; round-off: driving straight, omega and the sideways slip are 0 up to round-off
  # (baselines 5e-13..1.4e-11, measured differences up to 8.8e-12); the smallest physical values are
  # 5.6e-9 rad/s (wall_following) and 2.1e-7 m/s
  rms_omega_tracking_error: {abs: 1.0e-9, basis: round-off}
  max_lateral_slip: {abs: 1.0e-9, basis: round-off}
  # m; round-off: measured at most 1.3e-13 m; smallest baseline 2.2e-4 m
  kinematic_deviation: {abs: 1.0e-12, basis: round-off}
  # N^2 m^2 s, N m, J; round-off: measured at most 6e-14, 4e-14, 8e-13; baselines 0.1 and more
  effort: {abs: 1.0e-12, basis: round-off}
  peak_torque: {abs: 1.0e-12, basis: round-off}
  energy: {abs: 1.0e-11, basis: round-off}
  # m; round-off: measured at most 7e-15 m; baselines 0.6 m and more. No better direction: a robot
  # that stops moving must not count as an improvement (compared on both sides)
  path_length: {abs: 1.0e-12, basis: round-off}
  # goalkeeper (not measured by bench_noise yet). m; resolution: a micrometre, as final_position_error
  radial_error_rms: {abs: 1.0e-6, basis: resolution}
  final_radial_error: {abs: 1.0e-6, basis: resolution}
  intercept_error: {abs: 1.0e-6, basis: resolution}
  # rad; resolution: 1e-7 rad, as final_heading_error
  alpha_error_rms: {abs: 1.0e-7, basis: resolution}
  # s; quantum: one physics step (the band test runs on every recorded step)
  time_to_arc: {abs: 0.001, basis: quantum}
  # -; quantum: outcomes are 0 or 1 per shot and rates move by 1/n over n shots (1/16 for
  # goalkeeper_shots), so 0.01 flags any single shot that changes
  saved: {abs: 0.01, basis: quantum}
  save_rate: {abs: 0.01, basis: quantum}
  reachable: {abs: 0.01, basis: quantum}
  reachable_save_rate: {abs: 0.01, basis: quantum}
# scenarios:
#   parking:
#     settling_time: {rel: 0.05}
scenarios:
  # m; resolution: the skid-steer ends 1.3e-6 m behind the line's reference (physical, and 1.5x of it
  # lies inside the metric's 1e-6 m floor); 1e-7 m resolves it
  skid_line_tracking:
    final_position_error: {abs: 1.0e-7, basis: resolution}
  # rad/s, m/s; resolution: the first start lies on the goal's axis, so the robot backs straight in
  # and omega and the sideways slip are 0 up to round-off (1e-15..7e-14); 1e-9 is far below any gyro
  skid_parking:
    rms_omega_tracking_error: {abs: 1.0e-9, basis: resolution}
    max_lateral_slip: {abs: 1.0e-9, basis: resolution}
  skid_parking_slippery:
    rms_omega_tracking_error: {abs: 1.0e-9, basis: resolution}
    max_lateral_slip: {abs: 1.0e-9, basis: resolution}

# Across environments (the baseline made with another MuJoCo, numpy or platform; benchmarks/NOISE.md,
# "Across MuJoCo releases"), unless `wmrsim bench --strict`: every metric may also move by
# cross_version.rel relative, and by its unit's physical resolution below (a change smaller than the
# resolution means nothing physically: a turn in place's path length of 5e-9 m is zero); a chaotic
# metric by the band of its measured spread, or not at all (compared on pass/fail only).
floors:
  m: 1.0e-6          # a micrometre, far below wheel odometry or motion capture
  rad: 1.0e-6        # a microradian, below any heading sensor
  m/s: 1.0e-6        # a micrometre per second
  rad/s: 1.0e-6      # a microradian per second, below any gyro's bias stability
  N m: 1.0e-6        # a micronewton-metre, below any motor driver's torque resolution
  J: 1.0e-6          # a microjoule
  N^2 m^2 s: 1.0e-9  # effort: the torque floor squared over 1000 s
  s: 1.0e-3          # one physics step at the default 1 ms
  "-": 1.0e-4        # one step of a 10 s run at 1 ms (a fraction)
cross_version:
  # every metric: 1e-3 relative, as within one environment. Measured (benchmarks/cross_version.json,
  # NOISE.md; RK4 at 1 ms): MuJoCo 4.0.1 -> 4.1.0 moved every value above its floor outside the goalkeeper
  # by 7.4e-6 relative at most (open_loop_exercise's 1.06e-6 rad final heading; the rest by 1.3e-8), so
  # the band is far above the measured change and a 1.5x worse value still fails
  rel: 1.0e-3
  # Chaotic metrics (benchmarks/chaos.json, `python scripts/bench_chaos.py`): a 1e-9 m or 1e-9 rad
  # change of the start moves them by more than 1e-6 relative, through the ball's contacts. Each is
  # compared across environments within 4x its measured relative spread (rounded up), or, where that
  # band would reach 0.5 (a 1.5x change could not be told from chaos), on pass/fail only.
  chaotic:
    # measured with RK4 at 1 ms (docs/numerics.md): each band is the larger of 4x the measured spread and
    # the measured 4.0.1 -> 4.1.0 change (benchmarks/cross_version.json), rounded up
    goalkeeper_noisy_bearings:
      alpha_error_rms: {rel: 2.0e-2}            # spread 0.0032, release change 0.00027
      effort: {rel: 4.0e-3}                     # spread 0.00084, release change 6.3e-05
      energy: {rel: 3.0e-2}                     # spread 0.0062, release change 8.7e-05
      kinematic_deviation: {rel: 1.1e-1}        # spread 0.026, release change 0.00077 (the twin faces the run's ball)
      max_lateral_slip: {compare: outcome}      # spread 0.17
      path_length: {rel: 8.0e-3}                # spread 0.0019, release change 6.9e-05
      peak_torque: {rel: 1.0e-3}                # spread 9.8e-06 (the default band covers it)
      radial_error_rms: {rel: 6.0e-3}           # spread 0.0014, release change 0.00013
      rms_omega_tracking_error: {rel: 2.0e-2}   # spread 0.0044, release change 4.3e-06
      rms_v_tracking_error: {rel: 7.0e-2}       # spread 0.015, release change 1.1e-05
    goalkeeper_shots:
      alpha_error_rms: {rel: 1.0e-3}            # spread 8e-05, release change 1.4e-06 (the default band covers it)
      effort: {rel: 1.0e-2}                     # spread 0.0023, release change 1.1e-06
      energy: {rel: 3.0e-3}                     # spread 0.0006, release change 6.5e-08
      kinematic_deviation: {rel: 3.0e-2}        # spread 0.0058, release change 7.3e-06 (the twin faces the run's ball)
      path_length: {rel: 2.0e-3}                # spread 0.00028, release change 7.4e-07
      radial_error_rms: {rel: 1.0e-3}           # spread 1.4e-05, release change 3.1e-08 (the default band covers it)
      rms_omega_tracking_error: {rel: 2.0e-1}   # spread 0.026, release change 2.7e-06
      rms_v_tracking_error: {rel: 3.0e-2}       # spread 0.0057, release change 7.4e-07
      saturation_fraction: {rel: 5.0e-2}        # spread 0.012
