name: car_circle_fast
description: >
  car_circle_tracking at 3.5 m/s on slip tyres (the linear single-track tyre with f1tenth_gym's
  identified mu and cornering stiffnesses, docs/tyres.md): the reference unicycle runs around the
  2 m circle at a lateral acceleration of 6.1 m/s^2 (0.62 g). Kanayama's law knows only the
  kinematics, and the tyres' slip angles leave a steady tracking error its feedback does not
  remove: 0.146 m rms position error, against 4.4 mm with tyres.model=coulomb (MuJoCo's friction,
  on which the car corners kinematically). Higher gains lose the car (2.6 m with k2 = 8).
tags: [benchmark, tracking, car, tyres]
robot: carlike
plant: mujoco
duration: 16.0
timestep: 0.001
control_period: 0.01
start: [0.0, -2.3, 0.0]
task:
  type: tracking
  transient: 8.0
  track_tolerance: 0.02
  reference:
    type: circle
    center: [0.0, 0.0]
    radius: 2.0
    direction: ccw
    start_angle: -1.5707963267948966   # s = 0 at (0, -2)
    # from rest to 3.5 m/s (t_b = 1.71 s, 2.04 m/s^2), then 3.5 m/s; the move would end after the run
    timing: {type: lspb, distance: 120.0, duration: 36.0, cruise_speed: 3.5}
controller:
  type: kanayama
  k1: 1.5
  k2: 4.0
  k3: 4.0
inner_loop:
  type: computed_torque
  k_v: 20.0
  k_omega: 40.0
  k_position: 10.0
limits:
  v_max: 4.0
  omega_max: 3.0
  a_max: 2.5
  alpha_max: 6.0
score:
  # slip tyres: 146 mm RMS, 96 mm cross-track, 146 mm from the kinematic path (MuJoCo's friction: 4.4,
  # 2.4 and 4.4 mm); the bounds stand about 1.35x above the tyres' values
  rms_position_error: {max: 0.2}
  rms_cross_track_error: {max: 0.13}
  max_cross_track_error: {max: 0.13}
  kinematic_deviation: {max: 0.2}
