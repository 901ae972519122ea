name: figure8_path_following
description: >
  The figure eight of figure8_tracking (lemniscate of Gerono, half-width 1.5 m, 9.15 m a loop, tightest
  turns of radius 0.31 m) as a path-following problem: from (1.8, 0, -pi/2), 0.3 m outside the tip of
  the right lobe, run along it at v_L = 0.35 m/s with the path-following law of Samson 1995 (Canudas de
  Wit et al. 1993) through computed torque. The task tracks the arc length s within a 0.5 m window of
  the last projection, so at the crossing (passed twice a loop) the closest point stays on the branch
  the robot is on. Scored on the distance from the path and on the progress along it (one full loop).
tags: [benchmark, path_following]
robot: diffdrive
plant: mujoco
duration: 30.0
timestep: 0.001
control_period: 0.01
start: [1.8, 0.0, -1.5707963267948966]
task:
  type: path_following
  transient: 6.0
  track_tolerance: 0.02
  path:
    type: figure_eight
    center: [0.0, 0.0]
    size: 1.5
controller:
  type: path_following
  v_L: 0.35
  k1: 5.0
  k2: 2.8
inner_loop:
  type: computed_torque
limits:
  v_max: 0.6
  omega_max: 2.0
  a_max: 0.6
  alpha_max: 2.0
# Defaults (MuJoCo plant): RMS after 6 s 0.73 mm, max 3.1 mm (0.79 / 3.1 mm at a 0.5 ms step); one loop
# in 27.1 s, 1.11 loops within the 30 s. With a window as long as the path (a global projection,
# --set task.progress_window=20) the closest point jumps branches at the crossing: the law veers (max
# cross-track 5.3 cm) and path_progress counts the jumps (-8.1 m). (A start on the symmetry axis below
# the crossing would be equidistant from both branches: chaotic.)
score:
  path_completion: {min: 1.0}
  lap_time: {max: 28.5}
  mean_path_speed: {min: 0.33}
  rms_cross_track_error: {max: 0.002}
  max_cross_track_error: {max: 0.005}
  time_to_track: {max: 5.0}
  kinematic_deviation: {max: 0.02}
  saturation_fraction: {max: 0.0}
