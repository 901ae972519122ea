name: wall_following
description: >
  A wall follower (critically damped PD on the lateral error): drive along a real wall (a 6 m box geom on the x axis, on the robot's
  right) at 0.5 m, at v0 = 0.3 m/s, with the critically damped PD law (k2 = 1/s^2, k1 = sqrt(4 k2)
  = 2/s). The controller sees only the distance to the wall and the heading relative to it.
  Starts: 30 cm too far, 20 cm too close, and at the set distance but heading 0.3 rad away.
tags: [benchmark, wall]
robot: diffdrive
plant: mujoco
# e(t) = (e0 + (de0/dt + e0) t) exp(-t) for the double pole at -1/s: below 1 mm after ~9 s, so the
# scoring window starts at 9 s; 14 s at 0.3 m/s stays within the 6 m wall.
duration: 14.0
timestep: 0.001
control_period: 0.01
start:
  - [0.3, 0.8, 0.0]
  - [0.3, 0.3, 0.0]
  - [0.3, 0.5, 0.3]
task:
  type: wall
  origin: [0.0, 0.0]
  direction: 0.0
  length: 6.0
  side: right
  desired_distance: 0.5
  transient: 9.0
controller:
  type: wall_follower
  v0: 0.3
  k2: 1.0
  # k1 left out: sqrt(4 k2) = 2/s, critical damping
inner_loop:
  type: computed_torque
# The robot starts at rest and v0 = 0.3 m/s: a_max 0.8 m/s^2 brings it up in 0.4 s, within the
# robot's ~1.1 m/s^2 (the first 0.15 s touch the 0.5 N m torque limit while it also turns).
limits:
  v_max: 0.5
  omega_max: 1.5
  a_max: 0.8
  alpha_max: 3.0
# mean_path_speed after 9 s, the speed along the wall, is 0.300 m/s (v0) for every start: a robot
# that stops at the set distance fails its bound, 95% of v0.
score:
  mean_path_speed: {min: 0.285}
  rms_cross_track_error: {max: 0.001}
  max_cross_track_error: {max: 0.002}
