# Tolerances of `wmrsim bench`: a metric regresses when it is worse than the baseline by more than
# abs + rel * |baseline| ("worse" follows the metric's direction; abs is in the metric's unit).
# Precedence: built-in default (rel 0.02, abs 1e-9) <- default <- metrics.M <- scenarios.S.M; a level
# may set rel, abs or both. The absolute floors absorb round-off across platforms and MuJoCo builds
# on metrics whose baseline is near zero (a parked robot's final error is ~1e-13 m).
default: {rel: 0.02, abs: 1.0e-9}
metrics:
  final_position_error: {abs: 1.0e-4}      # m
  final_heading_error: {abs: 1.0e-3}       # rad
  settling_time: {abs: 0.05}               # s (5 control periods)
  rms_cross_track_error: {abs: 1.0e-4}     # m
  max_cross_track_error: {abs: 1.0e-4}     # m
  rms_v_tracking_error: {abs: 1.0e-4}      # m/s
  rms_omega_tracking_error: {abs: 1.0e-3}  # rad/s
  kinematic_deviation: {abs: 1.0e-3}       # m
  max_lateral_slip: {abs: 1.0e-3}          # m/s
  effort: {abs: 1.0e-3}                    # N^2 m^2 s
  peak_torque: {abs: 1.0e-3}               # N m
  energy: {abs: 1.0e-3}                    # J
  path_length: {abs: 1.0e-3}               # m
  saturation_fraction: {abs: 5.0e-3}       # -
  radial_error_rms: {abs: 1.0e-4}          # m (goalkeeper)
  final_radial_error: {abs: 1.0e-4}        # m
  alpha_error_rms: {abs: 1.0e-3}           # rad
  time_to_arc: {abs: 0.05}                 # s
  intercept_error: {abs: 1.0e-3}           # m
# scenarios:
#   parking:
#     settling_time: {rel: 0.05}
