name: parking
description: >
  Polar-coordinate parking (Siegwart & Nourbakhsh's example, gains (3, 8, -1.5)): the goal is the origin with heading 0 and the robot
  starts on a circle of radius 1.8 m, some starts facing away from the goal. Gains (3, 8, -1.5).
tags: [benchmark, pose]
robot: diffdrive
plant: mujoco
duration: 12.0
timestep: 0.001
control_period: 0.01
start:
  - [1.8, 0.0, 0.0]
  - [1.2728, 1.2728, 1.5708]
  - [0.0, 1.8, 3.1416]
  - [-1.2728, 1.2728, -1.5708]
  - [-1.8, 0.0, 0.0]
  - [-1.2728, -1.2728, 0.7854]
  - [0.0, -1.8, 3.1416]
  - [1.2728, -1.2728, -2.3562]
task:
  type: pose
  goal: [0.0, 0.0, 0.0]
controller:
  type: polar_pose
  k_rho: 3.0
  k_alpha: 8.0
  k_beta: -1.5
inner_loop:
  type: computed_torque
# The polar law asks for dv/dt ~ -k_rho v while braking; with k_rho = 3 the robot's ~1 m/s^2 only
# follows that below ~0.5 m/s, so parking runs slower than the robot's top speed (1.2 m/s).
limits:
  v_max: 0.5
  omega_max: 1.5
  a_max: 0.8
  alpha_max: 3.0
# Every start settles for good inside the task's default bands (2 cm, 0.05 rad) at 4.0-6.9 s.
score:
  final_position_error: {max: 0.01}
  final_heading_error: {max: 0.02}
  settling_time: {max: 8.0}
