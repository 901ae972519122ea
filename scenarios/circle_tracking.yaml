name: circle_tracking
description: >
  Track a reference unicycle running counter-clockwise at 0.3 m/s around a 1 m circle about the
  origin (omega_r = 0.3 rad/s), starting at (0, -1) heading +x; the robot starts 0.5 m outside
  it at (0, -1.5, 0). Kanayama's law (Kanayama et al. 1990) through computed torque.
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
  type: kanayama
  k1: 1.5
  k2: 10.0
  k3: 6.0
inner_loop:
  type: computed_torque
limits:
  v_max: 0.6
  omega_max: 2.0
  a_max: 0.6
  alpha_max: 2.0
# Defaults: RMS after 6 s 0.29 mm (kinematic plant 0.28 mm, the end of the transient). The MuJoCo
# plant keeps a steady 0.31 mm offset outward: a turning wheel slides sideways at
# v omega dmax timeconst / 2 (0.22 mm/s with the tyres' 0.005 s time constant), a side effect of how
# MuJoCo stabilizes the rolling constraint (see models/diffdrive.xml), and Kanayama's law settles
# where e2 (1 + k3 omega_r^2 / (k1 k2 v_r)) = -(k3 / k2) v_slip / v_r.
# See README "Tracking and path following".
# Position error against the reference at the same time, after the transient: 0.32 mm RMS, 0.82 mm max
# (MuJoCo plant); a robot that stays on the path but falls behind the reference fails it.
score:
  rms_position_error: {max: 0.005}
  max_position_error: {max: 0.02}
  rms_cross_track_error: {max: 0.02}
  max_cross_track_error: {max: 0.02}
  time_to_track: {max: 6.0}
  kinematic_deviation: {max: 0.02}
  saturation_fraction: {max: 0.0}
