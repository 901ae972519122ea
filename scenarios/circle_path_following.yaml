name: circle_path_following
description: >
  The circle of circle_tracking as a path-following problem: converge to the 1 m circle about the
  origin (counter-clockwise) from (0, -1.5, 0), 0.5 m outside it, and run along it at v_L = 0.3 m/s
  (the reference speed of circle_tracking), with the path-following law of Samson 1995
  (Canudas de Wit et al. 1993) through computed torque. The path counterpart of circle_tracking in
  the leaderboard's circle family (docs/leaderboard.md). It runs 24 s, long enough for one full lap
  (22.5 s), and is scored on completing it.
tags: [benchmark, path_following]
robot: diffdrive
plant: mujoco
duration: 24.0
timestep: 0.001
control_period: 0.01
start: [0.0, -1.5, 0.0]
task:
  type: path_following
  transient: 6.0
  track_tolerance: 0.02
  path:
    type: circle
    center: [0.0, 0.0]
    radius: 1.0
    direction: ccw
    start_angle: -1.5707963267948966
controller:
  type: path_following
  v_L: 0.3
  k1: 5.0
  k2: 2.8
inner_loop:
  type: computed_torque
limits:
  v_max: 0.6
  omega_max: 2.0
  a_max: 0.6
  alpha_max: 2.0
# Defaults (MuJoCo plant): after 6 s, RMS 3.9 mm, max 15.7 mm (still converging: the law's
# exponential rate is slower than Kanayama's on circle_tracking); time_to_track 5.66 s;
# mean_path_speed 0.2994 m/s, scored at 95% of v_L, so a robot that stops on the circle fails.
# path_completion 1.07 laps, lap_time 22.5 s: one lap is required.
score:
  path_completion: {min: 1.0}
  lap_time: {max: 23.5}
  mean_path_speed: {min: 0.285}
  rms_cross_track_error: {max: 0.006}
  max_cross_track_error: {max: 0.02}
  time_to_track: {max: 6.5}
  kinematic_deviation: {max: 0.02}
  saturation_fraction: {max: 0.0}
