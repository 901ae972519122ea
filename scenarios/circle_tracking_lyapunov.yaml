name: circle_tracking_lyapunov
description: >
  Track a reference unicycle running counter-clockwise at 0.3 m/s around a 1 m circle about the
  origin (omega_r = 0.3 rad/s), starting at (0, -1) heading +x; the robot starts 0.5 m outside
  it at (0, -1.5, 0). The Lyapunov law of Canudas de Wit et al. 1993 through computed torque.
tags: [benchmark, tracking]
robot: diffdrive
plant: mujoco
duration: 18.0
timestep: 0.001
control_period: 0.01
start: [0.0, -1.5, 0.0]
task:
  type: tracking
  transient: 6.0
  track_tolerance: 0.02
  reference:
    type: circle
    center: [0.0, 0.0]
    radius: 1.0
    direction: ccw
    start_angle: -1.5707963267948966   # s = 0 at (0, -1)
    timing: {type: constant, speed: 0.3}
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
# Defaults: RMS after 6 s 1.4 mm on both plants (the end of the transient). The MuJoCo plant adds
# a steady ~0.3 mm offset outward from the side slip of circle_tracking (models/diffdrive.xml).
# Position error against the reference at the same time, after the transient: 1.5 mm RMS, 7.3 mm max
# (MuJoCo plant); a robot that stays on the path but falls behind the reference fails it.
score:
  rms_position_error: {max: 0.005}
  max_position_error: {max: 0.02}
  rms_cross_track_error: {max: 0.02}
  max_cross_track_error: {max: 0.02}
  time_to_track: {max: 6.0}
  kinematic_deviation: {max: 0.02}
  saturation_fraction: {max: 0.0}
