name: open_loop_exercise
description: >
  The textbook open-loop wheel-speed exercise (r = 1, wheels d = 0.5 apart; poses at t = 0.5, 1, 2) scaled to
  the diffdrive robot and replayed open loop: a turn in place, a straight line, an arc about the
  left wheel. The kinematic plant lands on the exercise's scaled poses; the MuJoCo plant drifts,
  since nothing corrects the inner loop's tracking error.
tags: [benchmark, open_loop]
robot: diffdrive
plant: mujoco
# Scaling. Lengths scale by s = b / b_book = 0.19 / 0.25 = 0.76, so that the third segment still
# rotates about the left wheel (ICR at distance b); time by T = 4, so that the turn in place
# (book: pi rad in 0.5 s) fits the robot's torque. Wheel rates are then the book's times
# s r_book / (T r) = 0.76 / (4 * 0.0975) = 1.948717949, segment durations the exercise's times 4:
#   book t = 0.5, 1, 2  ->  t = 2, 4, 8 s, poses p(2) = (0, 0, pi), p(4) = (-0.76 pi/8, 0, pi),
#   p(8) = (0.76 (0.25 - pi/8), -0.19, pi/2) = (-0.108451302, -0.19, 1.570796327).
duration: 9.0
timestep: 0.001
# The open-loop command is a function of time only; running it every physics step lets the
# ramps pass the rate limiter untouched (see the open_loop docstring), so the kinematic plant
# integrates the planned motion exactly.
control_period: 0.001
start: [0.0, 0.0, 0.0]
task:
  type: pose
  goal: [-0.108451302091, -0.19, 1.5707963267948966]
controller:
  type: open_loop
  # The exercise's steps ask for infinite acceleration. Each segment is driven rest-to-rest instead,
  # 0.5 s linear ramps at its ends, same duration and same distance and turn: the boundary poses
  # are unchanged. Peaks: 2.09 rad/s (alpha 4.2 rad/s^2) in the turn, 0.20 m/s (0.40 m/s^2) on
  # the line, (-0.085 m/s, -0.45 rad/s) on the arc.
  ramp: 0.5
  segments:
    # book: wL = -pi/2, wR = pi/2 for 0.5 s (turn in place by pi)
    - {kind: wheels, duration: 2.0, left: -3.061038995805, right: 3.061038995805}
    # book: wL = wR = pi/4 for 0.5 s (straight line, pi/8 long)
    - {kind: wheels, duration: 2.0, left: 1.530519497903, right: 1.530519497903}
    # book: wL = 0, wR = -pi/4 for 1 s (backward arc about the left wheel, heading -pi/2)
    - {kind: wheels, duration: 4.0, left: 0.0, right: -1.530519497903}
inner_loop:
  type: computed_torque
# alpha_max 5 rad/s^2 passes the turn's 4.2 rad/s^2 ramps (the robot can do ~9.7 rad/s^2 in
# place with 0.5 N m per wheel); a_max 0.8 m/s^2 passes the line's 0.40 m/s^2.
limits:
  v_max: 1.2
  omega_max: 3.0
  a_max: 0.8
  alpha_max: 5.0
score:
  final_position_error: {max: 0.05}
  final_heading_error: {max: 0.05}
