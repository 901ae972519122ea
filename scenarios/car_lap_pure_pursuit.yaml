name: car_lap_pure_pursuit
description: >
  One lap of a closed rounded rectangle (6 m x 4 m, corner arcs of radius 1 m, 1.35 times the car's
  minimum turning radius; 18.3 m) at 1.5 m/s with the pure_pursuit law through computed torque. The car
  starts on the bottom side, 0.3 m to the right of the path. Compare car_lap_stanley,
  car_lap_pure_pursuit and kanayama (README "The car-like robot").
tags: [benchmark, path_following, car]
robot: carlike
plant: mujoco
duration: 13.0
timestep: 0.001
control_period: 0.01
start: [0.0, -2.3, 0.0]
task:
  type: path_following
  transient: 3.0
  track_tolerance: 0.05
  path:
    type: polyline
    waypoints: [[0.0, -2.0], [3.0, -2.0], [3.0, 2.0], [-3.0, 2.0], [-3.0, -2.0], [0.0, -2.0]]
    radius: 1.0
controller:
  type: pure_pursuit
  v_L: 1.5
  L_min: 0.4   # on the slip tyres (docs/tyres.md) 0.3 swings wide out of the corners and misses the lap
inner_loop:
  type: computed_torque
  k_v: 20.0
  k_omega: 40.0
  k_position: 10.0
limits:
  v_max: 2.0
  omega_max: 3.0
  a_max: 2.0
  alpha_max: 6.0
# Defaults (L_d = 0.45 m, MuJoCo plant): RMS after 3 s 8.9 mm, max 19.7 mm (pure pursuit cuts each
# corner where the curvature steps); one lap in 12.7 s, 1.025 laps within the 13 s.
# (Before the lap was closed, the path went on straight beyond its last waypoint and the car left it
# after one lap: 0.3 mm RMS, unscored progress.)
score:
  path_completion: {min: 0.98}
  lap_time: {max: 13.0}
  # slip tyres: 19 mm RMS, 44 mm at most (MuJoCo's friction, L_min 0.3: 8.8 mm and 20 mm, bounds 12 and 25 mm)
  rms_cross_track_error: {max: 0.025}
  max_cross_track_error: {max: 0.06}
