name: parking_samson
description: >
  Time-varying point stabilization with Samson's smooth time-periodic law (Samson 1993, 1995),
  from the same starts as parking_chained_form. Slow: the sideways error decays like a power of
  t (t^-1/4 for g = ||e_p||^2 sin t), not exponentially; one start stalls at ~3 cm.
  Scored against the band this law reaches in 20 s: settled for good within 4 cm and 0.05 rad
  of the goal by 12 s (in wmrsim 0.1 a 5 cm final error passed, although it never settled
  in the default 2 cm band).
tags: [benchmark, pose, parking_time_varying]
robot: diffdrive
plant: mujoco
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
  # the band the law reaches (the worst start stalls at 2.9 cm), not the default 2 cm
  settle_position_tol: 0.04
  settle_heading_tol: 0.05
controller:
  type: samson_time_varying
  # The defaults. A larger excitation_gain converges faster from far away but drives the
  # virtual cart into the v_max clip; k = 1 everywhere leaves 0.2-0.45 m after 20 s.
  k1: 1.0
  k2: 10.0
  k3: 1.0
  k5: 0.5
  excitation_gain: 5.0
  excitation_power: 2.0
  excitation_frequency: 1.0
inner_loop:
  type: computed_torque
limits:
  v_max: 0.5
  omega_max: 1.5
  a_max: 0.8
  alpha_max: 3.0
# Thresholds sized for the slow law: the worst start ends 2.9 cm away after 20 s and enters the
# 4 cm band for good at 10.0 s (the others at 8.8 s and 5.6 s; heading errors stay under 0.006 rad
# after 10 s).
score:
  final_position_error: {max: 0.04}
  final_heading_error: {max: 0.005}
  settling_time: {max: 12.0}
