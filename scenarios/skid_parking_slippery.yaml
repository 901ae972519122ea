name: skid_parking_slippery
description: >
  Polar-coordinate parking (Siegwart & Nourbakhsh's law, gains (3, 8, -1.5)) of the skid-steer on a floor of
  friction 0.3 (a slippery floor), from 4 starts on a 1.5 m circle around the goal (the origin, heading 0),
  two facing away. The law assumes a unicycle; the robot turns by sliding all four wheels.
tags: [benchmark, skidsteer, pose]
robot: skidsteer
plant: mujoco
surface: {friction: 0.3}
duration: 12.0
timestep: 0.001
control_period: 0.01
start:
  - [1.5, 0.0, 0.0]
  - [0.0, 1.5, 3.1416]
  - [-1.0607, -1.0607, 0.7854]
  - [1.0607, -1.0607, -2.3562]
task:
  type: pose
  goal: [0.0, 0.0, 0.0]
controller:
  type: polar_pose
  k_rho: 3.0
  k_alpha: 8.0
  k_beta: -1.5
inner_loop:
  type: computed_torque_friction
limits:
  v_max: 0.5
  omega_max: 1.5
  a_max: 0.8
  alpha_max: 3.0
# With computed torque and the friction term (eps 3 mm/s): final position 2-7 mm, heading 0.031-0.032 rad
# (the last few centi-radians turn slowly: the yaw command is small and the floor holds the wheels).
score:
  final_position_error: {max: 0.02}
  final_heading_error: {max: 0.05}
