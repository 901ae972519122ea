name: figure8_tracking_lyapunov
description: >
  Track a figure eight (lemniscate of Gerono, half-width 1.5 m, one loop in 30 s): the reference
  starts at the crossing (0, 0) heading 45 degrees; speed 0.31-0.44 m/s, tightest turns of radius
  0.31 m (omega_r up to 0.67 rad/s). The robot starts at (0, -0.3, 0). The Canudas de Wit / Samson
  law of Canudas de Wit et al. 1993 through computed torque.
tags: [benchmark, tracking]
robot: diffdrive
plant: mujoco
duration: 22.0
timestep: 0.001
control_period: 0.01
start: [0.0, -0.3, 0.0]
task:
  type: tracking
  transient: 6.0
  track_tolerance: 0.02
  reference:
    type: figure_eight
    center: [0.0, 0.0]
    size: 1.5
    period: 30.0
controller:
  type: lyapunov_tracking
  k: 10.0
  zeta: 0.7
  f_min: 0.2
inner_loop:
  type: computed_torque
limits:
  v_max: 0.6
  omega_max: 2.0
  a_max: 0.6
  alpha_max: 2.0
# Defaults: RMS after 6 s 1.1-1.4 mm on both plants (mostly the end of the transient); the side
# slip of circle_tracking (v omega dmax timeconst / 2, models/diffdrive.xml) adds a little on MuJoCo.
# Position error against the reference at the same time, after the transient: 1.5 mm RMS, 4.1 mm max
# (MuJoCo plant); a robot that stays on the path but falls behind the reference fails it.
score:
  rms_position_error: {max: 0.005}
  max_position_error: {max: 0.02}
  rms_cross_track_error: {max: 0.02}
  max_cross_track_error: {max: 0.02}
  time_to_track: {max: 8.0}
  kinematic_deviation: {max: 0.02}
  saturation_fraction: {max: 0.0}
