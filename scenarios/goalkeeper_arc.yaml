name: goalkeeper_arc
description: >
  Indiveri's goalkeeper law (RoboCamp 2002 notes, "Simulations"): the notes' two simulations in SI
  on MuJoCo. From range and bearing to its own goal's centre only, the robot converges to the arc
  of radius d = 1.5 m around it and drives along it (alpha -> pi/2). No ball: case 1 has
  u = u_max sin(f t), case 2 a constant u = 35 cm/s.
tags: [benchmark, goalkeeper]
robot: diffdrive
plant: mujoco
# Unit conversion from the notes (cm, s): V = 1/2 (h (d - r)^2 + (pi/2 - alpha)^2) is
# dimensionless, so h [m^-2] = 1e4 h [cm^-2]: 2.17e-4 cm^-2 = 2.17 m^-2 and 1.2e-4 cm^-2 = 1.2 m^-2;
# u = 35 cm/s = 0.35 m/s; gamma = 1/2 [1/s] is unchanged.
# The notes give neither d, u_max, f nor the start range. Chosen here: d = 1.5 m (an arc clear of a
# 2 m goal mouth), u_max = 0.5 m/s and f = 0.2 rad/s (a 31 s period: u changes sign, and the
# robot reverses along the arc), start ranges 3.5 m (case 1) and 0.5 m (case 2).
# The notes' start angles: case 1 alpha0 = pi, theta0 = pi/2 (in front of the goal, facing its
# centre); case 2 alpha0 = 0, theta0 = pi/4 (facing away from the goal). theta is the polar angle
# of P around the goal centre and the heading is phi = theta + alpha. The goal faces +y
# (direction pi/2), so theta = pi/2 is straight in front of it:
#   case 1: P = (0, 3.5), phi = pi/2 + pi = -pi/2;   case 2: P = 0.5 (cos pi/4, sin pi/4), phi = pi/4.
# With a constant u the robot goes round the whole circle, behind the goal line too, as in the
# notes' simulation: so the goal is drawn (lines only, physical: false) and there is no field.
duration: 45.0
timestep: 0.001
control_period: 0.01
start:
  - [0.0, 3.5, -1.5707963267948966]
  - [0.35355339059327373, 0.35355339059327373, 0.7853981633974483]
task:
  type: goalkeeper
  arc_radius: 1.5
  goal: {center: [0.0, 0.0], direction: 1.5707963267948966, physical: false}
  field: null
  # the approach takes about 15 s (case 1 starts with u = 0 and waits for sin(f t) to grow);
  # the arc metrics are scored from 25 s on
  transient: 25.0
controller:
  type: goalkeeper
  gamma: 0.5
  # d left out: the task's arc_radius. The two simulations differ in h and u: one entry per case.
  cases:
    - {h: 2.17, u_law: sine, u_max: 0.5, f: 0.2}   # case 1: h = 2.17e-4 cm^-2, u = u_max sin(f t)
    - {h: 1.2, u_law: constant, u0: 0.35}          # case 2: h = 1.2e-4 cm^-2, u = 35 cm/s
inner_loop:
  type: computed_torque
limits:
  v_max: 0.6
  omega_max: 2.0
  a_max: 0.8
  alpha_max: 3.0
score:
  radial_error_rms: {max: 0.02}
  alpha_error_rms: {max: 0.1}
