name: line_tracking_slip
description: >
  line_tracking (Kanayama's law through computed torque, 0.3 m/s along the 45-degree line from
  q0 = (3, 1, 0)) across a 2 m x 3 m patch of sliding friction 0.1 that covers the start and the
  line from (2, 2) to (4, 4), with the pose dead-reckoned from 2048-tick wheel encoders and
  corrected by a localization fix at 2 Hz (5 mm, 5 mrad; gain 0.3). The wheels slip while the
  robot turns onto the line, which odometry cannot see. With the fix the true error stays at
  4.6 mm RMS; without it (--set sensing.pose_fix=null) the estimate drifts by 1.25 m, the controller
  believes it tracks to 0.04 mm and the true error is 0.98 m RMS, failing every bound.
tags: [benchmark, tracking, sensing, surface]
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
surface:
  patches:
    - {center: [3.0, 2.5], size: [2.0, 3.0], friction: 0.1}   # x 2..4 m, y 1..4 m; wheels' own: 1.0
sensing:
  odometry:
    ticks_per_rev: 2048
  pose_fix: {rate: 2.0, position_std: 0.005, heading_std: 0.005, gain: 0.3}
  seed: 0
# Measured: rms_position_error 4.61 mm, final_position_error 4.57 mm, rms_cross_track_error
# 4.39 mm, rms_estimation_error 15.0 mm, final_estimation_error 0.93 mm.
score:
  rms_position_error: {max: 0.008}
  rms_cross_track_error: {max: 0.008}
  rms_estimation_error: {max: 0.025}
  final_estimation_error: {max: 0.005}
