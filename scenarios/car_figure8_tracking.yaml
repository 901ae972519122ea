name: car_figure8_tracking
description: >
  The car-like robot tracks a figure eight (lemniscate of Gerono, half-width 4.5 m, one loop in
  28 s): speed 1.0-1.4 m/s, tightest turns of radius 0.94 m (1.27 times the car's minimum turning
  radius). The reference starts at the crossing (0, 0) heading 45 degrees; the car starts at
  (0, -0.3, 0). Kanayama's law through computed torque.
tags: [benchmark, tracking, car]
robot: carlike
plant: mujoco
duration: 28.0
timestep: 0.001
control_period: 0.01
start: [0.0, -0.3, 0.0]
task:
  type: tracking
  transient: 8.0
  track_tolerance: 0.02
  reference:
    type: figure_eight
    center: [0.0, 0.0]
    size: 4.5
    period: 28.0
controller:
  type: kanayama
  k1: 1.5
  k2: 4.0
  k3: 4.0
inner_loop:
  type: computed_torque
  k_v: 20.0
  k_omega: 40.0
  k_position: 10.0
limits:
  v_max: 2.0
  omega_max: 3.0
  a_max: 2.0
  alpha_max: 6.0
score:
  rms_position_error: {max: 0.03}   # against p_r(t), after the transient (issue bound)
  rms_cross_track_error: {max: 0.03}
  max_cross_track_error: {max: 0.03}
  kinematic_deviation: {max: 0.2}
