name: skid_circle_tracking
description: >
  Kanayama tracking (Kanayama et al. 1990) of a reference unicycle running counter-clockwise at
  0.5 m/s around a 1 m circle (omega_r = 0.5 rad/s) by the skid-steer on a floor of friction 1.0
  (a high-grip floor), from 0.5 m outside it: every wheel slides sideways all the way round.
tags: [benchmark, skidsteer, tracking]
robot: skidsteer
plant: mujoco
surface: {friction: 1.0}
duration: 16.0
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
    start_angle: -1.5707963267948966
    timing: {type: constant, speed: 0.5}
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
