name: car_lap_kanayama
description: >
  One lap of the closed rounded rectangle of car_lap_stanley (6 m x 4 m, corner arcs of radius
  1 m; 18.3 m) as a tracking problem: a reference runs the lap at 1.5 m/s and Kanayama's law tracks
  it through computed torque. The car starts on the bottom side, 0.3 m to the right of the path.
  The tracking counterpart of car_lap_stanley and car_lap_pure_pursuit (README "The car-like robot").
tags: [benchmark, tracking, car]
robot: carlike
plant: mujoco
duration: 13.0
timestep: 0.001
control_period: 0.01
start: [0.0, -2.3, 0.0]
task:
  type: tracking
  transient: 3.0
  track_tolerance: 0.05
  reference:
    type: polyline
    timing: {type: constant, speed: 1.5}
    waypoints: [[0.0, -2.0], [3.0, -2.0], [3.0, 2.0], [-3.0, 2.0], [-3.0, -2.0], [0.0, -2.0]]
    radius: 1.0
controller:
  type: kanayama
  k1: 1.5
  # on the slip tyres (docs/tyres.md) k2 = k3 = 4 swing the car off its lap (0.76 m RMS from the
  # reference): the tyres' lag under a high-gain law; k2 = 1 keeps it
  k2: 1.0
  k3: 4.0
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
# On the slip tyres: RMS after 3 s 88 mm, max 172 mm from the path; 105 mm RMS and 202 mm at most
# from the reference at the same time (on MuJoCo's friction with k2 = 4: 64, 128, 76 and 133 mm): the reference's curvature steps from 0 to 1/m where an arc begins, and
# the car's steering (rate-limited to 3.2 rad/s) cannot step (README "The car-like robot").
score:
  rms_position_error: {max: 0.14}
  max_position_error: {max: 0.27}
  rms_cross_track_error: {max: 0.12}
  max_cross_track_error: {max: 0.23}
