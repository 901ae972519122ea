name: skid_turn_in_place
description: >
  Open-loop turns in place of the skid-steer (Jackal-like, models/skidsteer.xml) on a floor of
  friction 1.0 (a high-grip floor): a half turn to the left, then a quarter turn back, planned as twists and
  driven by per-side wheel-speed PI loops, which turn omega into wheel rates through the robot's
  kinematic model. With the ICR model (robot skidsteer, b_eff = chi b, chi = 1.49) the robot lands on
  the planned heading; with the differential-drive model (--set robot=skidsteer_diffdrive_model) it
  turns chi times too little (docs/skidsteer.md).
tags: [benchmark, skidsteer, open_loop]
robot: skidsteer
plant: mujoco
surface: {friction: 1.0}
duration: 7.0
timestep: 0.001
# the open-loop command is a function of time only (see open_loop_exercise)
control_period: 0.001
start: [0.0, 0.0, 0.0]
task:
  type: pose
  goal: [0.0, 0.0, 1.5707963267948966]
controller:
  type: open_loop
  ramp: 0.5
  segments:
    - {kind: turn, duration: 3.0, angle: 3.141592653589793}
    - {kind: turn, duration: 2.5, angle: -1.5707963267948966}
inner_loop:
  type: pid
  k_p: 4.0
  k_i: 40.0
limits:
  v_max: 1.0
  omega_max: 2.0
  a_max: 1.0
  alpha_max: 3.0
score:
  final_heading_error: {max: 0.05}
  final_position_error: {max: 0.05}
