name: car_delay
description: >
  car_figure8_tracking (Kanayama's law through computed torque on the car, a figure eight at
  1.0-1.4 m/s with turns of 0.94 m radius) with latency: the controller sees the pose measured one
  control period (10 ms) earlier, and its command (speed and steering) reaches the inner loop three
  periods (30 ms) after it computed it. The delays cost an order of magnitude: rms_position_error
  10.4 mm against car_figure8_tracking's 1.4 mm (command delay alone: 5.1 mm).
tags: [benchmark, tracking, car, delay]
robot: carlike
plant: mujoco
duration: 28.0
timestep: 0.001
control_period: 0.01
start: [0.0, -0.3, 0.0]
task:
  type: tracking
  transient: 8.0
  track_tolerance: 0.02
  reference:
    type: figure_eight
    center: [0.0, 0.0]
    size: 4.5
    period: 28.0
controller:
  type: kanayama
  k1: 1.5
  k2: 8.0   # on the slip tyres (docs/tyres.md): 4.0 leaves 7.7 mm rms cross-track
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
delay:
  measurement: 1   # control periods (10 ms)
  command: 3       # control periods (30 ms)
# Measured: rms_position_error 10.4 mm, rms_cross_track_error 3.8 mm.
score:
  rms_position_error: {max: 0.015}
  rms_cross_track_error: {max: 0.006}
  kinematic_deviation: {max: 0.2}
