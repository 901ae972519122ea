name: car_circle_tracking
description: >
  The car-like robot tracks a reference unicycle running counter-clockwise around a 2 m circle
  about the origin (2.7 times the minimum turning radius), accelerating from rest at 1 m/s^2 to
  2 m/s (omega_r = 1 rad/s, lateral acceleration 2 m/s^2); the car starts 0.3 m outside it.
  Kanayama's law through computed torque. At this speed the slip tyres (docs/tyres.md) slip
  measurably: P's sideslip velocity reaches 72 mm/s (max_lateral_slip, a sideslip angle of 2 degrees;
  5 mm/s on MuJoCo's friction), and the lateral gain k2 is doubled to hold the circle.
tags: [benchmark, tracking, car]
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
    # from rest to 2 m/s at 1 m/s^2 (t_b = 2 s), then 2 m/s; the move would end at 40 s, after the run
    timing: {type: lspb, distance: 76.0, duration: 40.0, cruise_speed: 2.0}
controller:
  type: kanayama
  k1: 1.5
  k2: 8.0   # on the slip tyres (docs/tyres.md): 4.0 leaves 33 mm cross-track; on MuJoCo's friction 4.0 gave 1.8 mm
  k3: 4.0
inner_loop:
  type: computed_torque
  k_v: 20.0
  k_omega: 40.0
  k_position: 10.0
limits:
  v_max: 3.0
  omega_max: 3.0
  a_max: 2.0
  alpha_max: 6.0
score:
  rms_position_error: {max: 0.03}   # against p_r(t), after the transient (issue bound)
  rms_cross_track_error: {max: 0.03}
  max_cross_track_error: {max: 0.03}
  kinematic_deviation: {max: 0.2}
