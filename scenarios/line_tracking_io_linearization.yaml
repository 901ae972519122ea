name: line_tracking_io_linearization
description: >
  The line-tracking example with input-output feedback linearization (Siciliano et al. 2009, ch. 11; De Luca et al. 2001): the point
  0.15 m ahead of the axle tracks the same point on the reference unicycle of line_tracking
  (0.3 m/s along the 45-degree line through (0, 0), starting at (2, 2)); PD poles at -1, -1.
tags: [benchmark, tracking]
robot: diffdrive
plant: mujoco
duration: 20.0
timestep: 0.001
control_period: 0.01
start: [3.0, 1.0, 0.0]
task:
  type: tracking
  transient: 10.0
  track_tolerance: 0.02
  reference:
    type: line
    start: [0.0, 0.0]
    heading: 0.7853981633974483
    timing: {type: constant, speed: 0.3, s0: 2.8284271247461903}
controller:
  type: io_linearization
  x_m: 0.15
  y_m: 0.0
  k_p: 1.0
  k_v: 2.0
inner_loop:
  type: computed_torque
limits:
  v_max: 0.6
  omega_max: 2.0
  a_max: 0.6
  alpha_max: 2.0
# P converges more slowly than the controlled point: the heading's zero dynamics decay at
# v_r / x_m = 2 rad/s only once the point has converged. Defaults: RMS after 10 s ~1 mm.
# Position error against the reference at the same time, after the transient: 1.6 mm RMS, 6.6 mm max
# (MuJoCo plant); a robot that stays on the path but falls behind the reference fails it.
score:
  rms_position_error: {max: 0.003}
  max_position_error: {max: 0.01}
  rms_cross_track_error: {max: 0.003}
  max_cross_track_error: {max: 0.008}
  time_to_track: {max: 9.0}
  kinematic_deviation: {max: 0.02}
  saturation_fraction: {max: 0.0}
