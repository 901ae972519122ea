name: car_line_tracking
description: >
  The car-like robot tracks a reference unicycle running at 1 m/s along the straight line through
  (0, 0) at 45 degrees, from q0 = (3, 1, 0): 1.41 m off the line, turned 45 degrees from it. The
  reference starts at (2, 2), the foot of the perpendicular from q0. Kanayama's law through computed
  torque on the car's pseudo-velocities (v, phi_dot); the shaper keeps the command within the
  car's curvature bound (minimum turning radius 0.74 m).
tags: [benchmark, tracking, car]
robot: carlike
plant: mujoco
duration: 14.0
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
    heading: 0.7853981633974483   # 45 degrees
    timing: {type: constant, speed: 1.0, s0: 2.8284271247461903}   # s0 = |(2, 2)|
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
  kinematic_deviation: {max: 0.1}
