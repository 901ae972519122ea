name: skid_parking_chained_form_slippery
description: >
  Time-varying point stabilization of the skid-steer with M'Closkey-Murray's homogeneous law on the
  chained form (M'Closkey & Murray 1997), floor friction 0.3 (a slippery floor), from a pure sideways offset
  and an oblique start (as parking_chained_form): the law wiggles, so the robot turns back and forth
  in place, sliding its wheels each time.
tags: [benchmark, skidsteer, pose, parking_time_varying]
robot: skidsteer
plant: mujoco
surface: {friction: 0.3}
duration: 20.0
timestep: 0.001
control_period: 0.01
start:
  - [0.0, 0.5, 0.0]
  - [-0.6, 0.3, 0.5]
task:
  type: pose
  goal: [0.0, 0.0, 0.0]
controller:
  type: chained_form
  rate: 2.0
  length_scale: 1.0
inner_loop:
  type: computed_torque_friction
limits:
  v_max: 0.5
  omega_max: 1.5
  a_max: 0.8
  alpha_max: 3.0
score:
  final_position_error: {max: 0.01}
  final_heading_error: {max: 0.02}
