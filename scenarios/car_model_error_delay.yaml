name: car_model_error_delay
description: >
  car_model_error (the car tracks a line at 45 degrees at 1 m/s from (3, 1, 0) with an inner-loop
  model 30% light in mass and yaw inertia, its wheels 10% too large and its centre of mass at the
  rear axle) with latency on top: the controller sees the pose measured one control period (10 ms)
  earlier, and its command (speed and steering) reaches the inner loop three periods (30 ms) after
  it was computed. On the car's slip tyres even the true model leaves the kinematic car's path by
  81 mm (the slip angles of the turn onto the line); the robust term (Fierro & Lewis 1997; Slotine
  & Li 1991, boundary layer) keeps it at 84 mm, and plain computed torque with the same wrong model
  leaves it by 231 mm. Compare with
  `wmrsim run car_model_error_delay --set inner_loop.type=computed_torque`.
tags: [benchmark, tracking, car, robustness, delay]
robot: carlike
plant: mujoco
duration: 14.0
timestep: 0.001
control_period: 0.01
start: [3.0, 1.0, 0.0]
task:
  type: tracking
  transient: 8.0
  track_tolerance: 0.02
  reference:
    type: line
    start: [0.0, 0.0]
    heading: 0.7853981633974483   # 45 degrees
    timing: {type: constant, speed: 1.0, s0: 2.8284271247461903}   # s0 = |(2, 2)|
controller:
  type: kanayama
  k1: 1.5
  k2: 4.0
  k3: 4.0
inner_loop:
  type: robust_computed_torque
  k_v: 5.0
  k_omega: 40.0
  k_position: 10.0
  model_error:
    mass: 0.7                      # [-] factor on the true 3.74 kg
    yaw_inertia: 0.7               # [-] factor on the true yaw inertia about P
    wheel_radius: 1.1              # [-] the model's wheels are 10% too large
    com_offset: {value: 0.0}       # [m] the model puts the centre of mass on the rear axle (true 0.171 m)
delay:
  measurement: 1   # control periods (10 ms)
  command: 3       # control periods (30 ms): speed and steering
limits:
  v_max: 2.0
  omega_max: 3.0
  a_max: 2.0
  alpha_max: 6.0
score:
  rms_position_error: {max: 0.03}
  rms_cross_track_error: {max: 0.03}
  max_cross_track_error: {max: 0.03}
  # on the slip tyres: true model 81 mm, robust 84 mm, plain computed torque 231 mm (MuJoCo's friction:
  # 4.4, 6.8 and 164 mm)
  kinematic_deviation: {max: 0.15}
