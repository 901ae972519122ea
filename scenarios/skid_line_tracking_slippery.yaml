name: skid_line_tracking_slippery
description: >
  Kanayama tracking (Kanayama et al. 1990) of a reference unicycle at 0.5 m/s along the line through
  the origin at 45 degrees by the skid-steer on a floor of friction 0.3 (a slippery floor), from q0 = (3, 1, 0)
  as in line_tracking: the transient turns by sliding, the line itself needs none.
tags: [benchmark, skidsteer, tracking]
robot: skidsteer
plant: mujoco
surface: {friction: 0.3}
duration: 16.0
timestep: 0.001
control_period: 0.01
start: [3.0, 1.0, 0.0]
task:
  type: tracking
  transient: 8.0
  track_tolerance: 0.02
  reference:
    type: line
    start: [0.0, 0.0]
    heading: 0.7853981633974483
    timing: {type: constant, speed: 0.5, s0: 2.8284271247461903}
controller:
  type: kanayama
  k1: 1.5
  k2: 10.0
  k3: 6.0
inner_loop:
  type: computed_torque_friction
limits:
  v_max: 1.0
  omega_max: 2.0
  a_max: 1.0
  alpha_max: 3.0
score:
  rms_position_error: {max: 0.01}
  max_position_error: {max: 0.03}
