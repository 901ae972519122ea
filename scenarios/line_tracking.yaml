name: line_tracking
description: >
  A classic line-tracking example: track a reference unicycle running at 0.3 m/s along the straight line through
  (0, 0) at 45 degrees, from q0 = (3, 1, 0). The reference starts at (2, 2), the foot of the
  perpendicular from q0, so the robot starts 1.41 m off the line, 1 m ahead of the reference
  along its own heading and turned 45 degrees from it. Kanayama's law (Kanayama et al. 1990) through
  computed torque (eqs. 25, 30).
tags: [benchmark, tracking]
robot: diffdrive
plant: mujoco
duration: 20.0
timestep: 0.001
control_period: 0.01
start: [3.0, 1.0, 0.0]
task:
  type: tracking
  # the tracking-error metrics count from t = 10 s ("after the transient")
  transient: 10.0
  track_tolerance: 0.02
  reference:
    type: line
    start: [0.0, 0.0]
    heading: 0.7853981633974483   # 45 degrees
    timing: {type: constant, speed: 0.3, s0: 2.8284271247461903}   # s0 = |(2, 2)|
controller:
  type: kanayama
  k1: 1.5
  k2: 10.0
  k3: 6.0
inner_loop:
  type: computed_torque
# Feasible for the robot (~1 m/s^2 straight, 0.5 N m per wheel): a_max and alpha_max together
# need about 0.4 N m on the outer wheel, so the inputs never saturate.
limits:
  v_max: 0.6
  omega_max: 2.0
  a_max: 0.6
  alpha_max: 2.0
# Defaults reach 0.17 mm RMS after 10 s (kinematic plant 0.18 mm) and enter the 2 cm band at
# 7.0 s; kinematic_deviation is 2.2 mm. The issue's bound is 2 mm after 10 s.
# Position error against the reference at the same time, after the transient: 0.17 mm RMS, 0.86 mm max
# (MuJoCo plant); a robot that stays on the path but falls behind the reference fails it.
score:
  rms_position_error: {max: 0.002}
  max_position_error: {max: 0.005}
  rms_cross_track_error: {max: 0.002}
  max_cross_track_error: {max: 0.005}
  time_to_track: {max: 8.5}
  kinematic_deviation: {max: 0.02}
  saturation_fraction: {max: 0.0}
