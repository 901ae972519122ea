name: line_tracking_path_following
description: >
  The line-tracking example as a path-following problem: converge to the straight line through (0, 0) at
  45 degrees from q0 = (3, 1, 0) (b = -1.41 m, e_theta = -45 degrees) at v_L = 0.4 m/s, with the
  law (Samson 1995; Canudas de Wit et al. 1993) through computed torque.
tags: [benchmark, path_following]
robot: diffdrive
plant: mujoco
duration: 20.0
timestep: 0.001
control_period: 0.01
start: [3.0, 1.0, 0.0]
task:
  type: path_following
  transient: 10.0
  track_tolerance: 0.02
  path:
    type: line
    start: [0.0, 0.0]
    heading: 0.7853981633974483   # 45 degrees
controller:
  type: path_following
  v_L: 0.4
  k1: 5.0
  k2: 2.8
inner_loop:
  type: computed_torque
limits:
  v_max: 0.6
  omega_max: 2.0
  a_max: 0.6
  alpha_max: 2.0
# Defaults: RMS after 10 s 0.24 mm; time_to_track 7.8 s; the issue's bound is 2 mm after 10 s.
# mean_path_speed after 10 s is 0.400 m/s (v_L): a robot that stops on the path fails its bound,
# 95% of v_L. path_progress over the whole run is 6.24 m (the line is unbounded, so it has no
# completion or lap time): scored at 95% of it.
score:
  path_progress: {min: 5.9}
  mean_path_speed: {min: 0.38}
  rms_cross_track_error: {max: 0.002}
  max_cross_track_error: {max: 0.005}
  time_to_track: {max: 9.0}
  kinematic_deviation: {max: 0.02}
  saturation_fraction: {max: 0.0}
