name: line_tracking_odometry
description: >
  line_tracking (Kanayama's law through computed torque, 0.3 m/s along the 45-degree line from
  q0 = (3, 1, 0)) with the pose and twist dead-reckoned from the wheel encoders: 1024 ticks per
  revolution and 1 mrad of noise on each wheel's increment per control period, integrated along
  exact arcs. The controller believes it tracks to 0.7 mm (estimated_final_position_error) while
  its estimate drifts by 37 mm over 20 s, and the true error follows the drift (30 mm RMS, against
  line_tracking's 0.17 mm): the estimation metrics tell the estimate's failure from the controller's.
tags: [benchmark, tracking, sensing]
robot: diffdrive
plant: mujoco
duration: 20.0
timestep: 0.001
control_period: 0.01
start: [3.0, 1.0, 0.0]
task:
  type: tracking
  transient: 10.0
  track_tolerance: 0.02
  reference:
    type: line
    start: [0.0, 0.0]
    heading: 0.7853981633974483   # 45 degrees
    timing: {type: constant, speed: 0.3, s0: 2.8284271247461903}   # s0 = |(2, 2)|
controller:
  type: kanayama
  k1: 1.5
  k2: 10.0
  k3: 6.0
inner_loop:
  type: computed_torque
limits:
  v_max: 0.6
  omega_max: 2.0
  a_max: 0.6
  alpha_max: 2.0
sensing:
  odometry:
    ticks_per_rev: 1024   # quantization 6.1 mrad: 0.6 mm of wheel travel
    noise: 0.001          # [rad] per wheel and control period: a random walk
  seed: 0
# Measured: rms_position_error 30.3 mm, final_position_error 37.1 mm, rms_estimation_error
# 25.8 mm, final_estimation_error 37.5 mm, estimated_final_position_error 0.65 mm.
score:
  rms_position_error: {max: 0.045}
  rms_estimation_error: {max: 0.04}
  final_estimation_error: {max: 0.055}
  estimated_final_position_error: {max: 0.002}
