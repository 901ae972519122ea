name: parking_chained_form
description: >
  Time-varying point stabilization with M'Closkey-Murray's homogeneous law on the chained form
  (M'Closkey & Murray 1997), from the same starts as parking_samson: a pure sideways offset (the
  case no smooth time-invariant law can fix, Brockett), and two oblique starts. Exponential:
  the homogeneous norm rho decays as exp(-0.119 rate t), here exp(-0.238 t).
tags: [benchmark, pose, parking_time_varying]
robot: diffdrive
plant: mujoco
# 20 s is ~4.8 time constants of rho at rate 2: rho drops from ~0.7 to ~0.008; the position
# error oscillates with amplitude ~ rho L and the heading error ~ rho (z1 ~ rho cos t).
duration: 20.0
timestep: 0.001
control_period: 0.01
start:
  - [0.0, 0.5, 0.0]
  - [-0.6, 0.3, 0.5]
  - [0.5, -0.4, -0.8]
task:
  type: pose
  goal: [0.0, 0.0, 0.0]
controller:
  type: chained_form
  # twice the textbook time scale: rate 1 (the textbook's) ends 3-5 cm away after 20 s; rate 3 runs
  # into the v_max / omega_max below and ends worse (up to 5 mm) than rate 2 (under 1 mm).
  rate: 2.0
  length_scale: 1.0
inner_loop:
  type: computed_torque
# The same limits as parking_samson, so that only the law differs. The first second asks for
# more than the robot's ~1.1 m/s^2 and touches the 0.5 N m torque limit (about 1% of the steps).
limits:
  v_max: 0.5
  omega_max: 1.5
  a_max: 0.8
  alpha_max: 3.0
# The law oscillates while rho decays, so a final error alone could catch a lucky crossing: every
# start also stays inside the default bands (2 cm, 0.05 rad) for good from 11.6-14.6 s on.
score:
  final_position_error: {max: 0.003}
  final_heading_error: {max: 0.01}
  settling_time: {max: 16.0}
