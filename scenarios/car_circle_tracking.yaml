name: car_circle_tracking
description: >
  The car-like robot tracks a reference unicycle running counter-clockwise at 2 m/s around a 2 m
  circle about the origin (omega_r = 1 rad/s, lateral acceleration 2 m/s^2, 2.7 times the
  minimum turning radius), starting 0.3 m outside it. Kanayama's law through computed torque.
  At this speed the tyres slip measurably: P's sideslip shows in max_lateral_slip.
tags: [benchmark, tracking, car]
robot: carlike
plant: mujoco
duration: 16.0
timestep: 0.001
control_period: 0.01
start: [0.0, -2.3, 0.0]
task:
  type: tracking
  transient: 8.0
  track_tolerance: 0.02
  reference:
    type: circle
    center: [0.0, 0.0]
    radius: 2.0
    direction: ccw
    start_angle: -1.5707963267948966   # s = 0 at (0, -2)
    timing: {type: constant, speed: 2.0}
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
  v_max: 3.0
  omega_max: 3.0
  a_max: 2.0
  alpha_max: 6.0
score:
  rms_cross_track_error: {max: 0.03}
  max_cross_track_error: {max: 0.03}
  kinematic_deviation: {max: 0.2}
