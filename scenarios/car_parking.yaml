name: car_parking
description: >
  Parallel parking of the car-like robot into a slot between two parked cars (boxes 0.5 m x 0.32 m)
  along a kerb, all physical geoms; the slot is 1.1 m long (2.3 car lengths: the two-arc plan with
  R = 1 m is not the shortest, a Reeds-Shepp plan would fit a shorter one). From four starts beside
  the front parked car, heading +x, the car drives forward to the start of the manoeuvre, stops
  (a cusp) and reverses along two arcs into the slot. Goal (0, 0, 0) is P, the rear-axle midpoint.
  min_clearance is the footprint's smallest distance from the boxes: any contact fails the case.
tags: [benchmark, pose, car]
robot: carlike
plant: mujoco
duration: 11.0
timestep: 0.001
control_period: 0.01
start:
  - [0.0, 0.45, 0.0]
  - [0.3, 0.5, 0.0]
  - [-0.2, 0.4, 0.0]
  - [0.2, 0.55, 0.0]
task:
  type: parallel_parking
  goal: [0.0, 0.0, 0.0]
  boxes:
    - {center: [-0.375, 0.0], size: [0.5, 0.32], height: 0.12}   # parked car behind the slot
    - {center: [1.23, 0.0], size: [0.5, 0.32], height: 0.12}     # parked car ahead of the slot
    - {center: [0.4, -0.26], size: [2.8, 0.08], height: 0.04}    # kerb
controller:
  type: car_parking
  radius: 1.0
  speed: 0.4
  accel: 0.5
inner_loop:
  type: computed_torque
  k_v: 20.0
  k_omega: 40.0
  k_position: 10.0
limits:
  v_max: 1.0
  omega_max: 2.0
  a_max: 1.0
  alpha_max: 4.0
score:
  final_position_error: {max: 0.05}
  final_heading_error: {max: 0.05}
  min_clearance: {min: 0.0}
