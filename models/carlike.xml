<!--
  1/10-scale car-like robot (wmrsim "carlike"), F1TENTH-sized (f1tenth_gym's vehicle parameters):
  3.74 kg, yaw inertia 0.047 kg m^2 about the centre of mass, l_r = 0.171 m and l_f = 0.159 m
  (wheelbase L = 0.330 m), centre of mass 0.074 m above the floor, steering limit +-0.419 rad.

  Frame: the root body's origin is the rear-axle midpoint P (DESIGN.md), at axle height, x forward,
  y left, z up. wmrsim attaches this model to an arena and adds the free joint to the attachment
  frame, so the free joint's velocities are those of P.

  Mass budget (kg): chassis 3.29 (explicit inertial: centre 0.1693 m ahead of P, 0.0273 m above the
  axles), four wheels 0.1 each, two steering knuckles 0.02 each, steering rack 0.01: total 3.74 kg,
  centre of mass 0.171 m ahead of P and 0.024 m above the axles (0.074 m above the floor).
  Wheels: radius r = 0.05 m, width 0.045 m, track 0.28 m (half track b = 0.14 m).

  Drive: ONE motor through an OPEN DIFFERENTIAL. The actuator "drive" acts on the fixed tendon
  "differential" = (q_rear_left + q_rear_right) / 2, so a drive torque T puts T/2 on each rear wheel
  (the open differential's equal split) and the wheels may turn at different rates; the tendon's
  velocity is the mean rear-wheel rate. The differential's own inertia is left out.

  Steering: Ackermann geometry. A virtual steering joint "steering" (the bicycle-equivalent angle
  phi, on a light rack body at the front-axle midpoint) carries the steering actuator; each front
  knuckle's kingpin (vertical, through the wheel centre) is coupled to it by an <equality><joint>
  polynomial, the fourth-order Taylor series of
      delta = atan(tan(phi) / (1 -+ c tan(phi))),  c = (track / 2) / wheelbase = 0.14 / 0.33
  (minus for the left wheel: the inner wheel of a left turn). Its angle error is at most 0.146
  degree at |phi| = 0.419 rad, and cot(delta_outer) - cot(delta_inner) = track / wheelbase to 6e-5.
  The equality constraints use solref 0.005 s (MuJoCo's default 0.02 s lets them give noticeably);
  tests/test_carlike.py measures what they hold.
  Steering actuator: a torque motor (0.5 N m) on the virtual joint, under the inner loop. The virtual
  joint has a stiff stop at +-0.419 rad (the servo's limit).

  Tyres: ellipsoids (one contact point each, as on the differential drive), solref 0.005 s.
  MuJoCo only skips contacts between a body and its direct parent, so the wheel-chassis and
  wheel-knuckle-rack pairs that are not parent and child are excluded explicitly.
-->
<mujoco model="carlike">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="wheel">
      <joint type="hinge" axis="0 1 0" damping="0.0005"/>
      <geom type="ellipsoid" size="0.05 0.0225 0.05" mass="0.1" condim="3" friction="1.0 0.005 0.0001"
            solref="0.005 1" priority="1" group="3" rgba="0.1 0.1 0.1 1"/>
      <default class="wheel_visual">
        <geom type="cylinder" size="0.05 0.0225" euler="1.5707963267948966 0 0" mass="0"
              contype="0" conaffinity="0" group="1" rgba="0.1 0.1 0.1 1"/>
      </default>
    </default>
    <default class="knuckle">
      <joint type="hinge" axis="0 0 1" range="-0.6 0.6" damping="0.001" armature="0.0001"/>
      <geom type="box" size="0.008 0.008 0.012" mass="0.02" contype="0" conaffinity="0" group="1"
            rgba="0.5 0.5 0.5 1"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" mass="0"/>
    </default>
  </default>

  <worldbody>
    <body name="chassis">
      <inertial pos="0.16931 0 0.02728" mass="3.29" diaginertia="0.006 0.024 0.0259"/>
      <!-- collision shell: it clears the floor by 5 cm and collides with obstacles (parking slots) -->
      <geom name="chassis" type="box" size="0.24 0.09 0.03" pos="0.165 0 0.03" mass="0"
            rgba="0.1 0.35 0.75 1"/>
      <geom name="body_shell" class="visual" type="box" size="0.2 0.1 0.02" pos="0.17 0 0.075"
            rgba="0.15 0.45 0.85 1"/>
      <site name="reference_point" pos="0 0 0" size="0.01" rgba="1 1 0 1"/>
      <site name="front_axle" pos="0.33 0 0" size="0.01" rgba="1 0.5 0 1"/>
      <site name="heading" pos="0.40 0 0.1" size="0.01" rgba="0 1 0 1"/>
      <camera name="tracking" mode="trackcom" pos="-1.0 0 0.7" xyaxes="0 -1 0 0.57 0 0.82"/>

      <body name="rear_left" pos="0 0.14 0">
        <joint name="rear_left" class="wheel"/>
        <geom name="rear_left" class="wheel"/>
        <geom name="rear_left_visual" class="wheel_visual"/>
      </body>
      <body name="rear_right" pos="0 -0.14 0">
        <joint name="rear_right" class="wheel"/>
        <geom name="rear_right" class="wheel"/>
        <geom name="rear_right_visual" class="wheel_visual"/>
      </body>

      <!-- the bicycle-equivalent steering joint phi: a light rack at the front-axle midpoint -->
      <body name="steering_rack" pos="0.33 0 0">
        <joint name="steering" type="hinge" axis="0 0 1" range="-0.419 0.419" solreflimit="0.002 1" damping="0.002" armature="0.0005"/>
        <geom name="steering_rack" class="visual" type="box" size="0.01 0.1 0.005" mass="0.01"
              rgba="0.6 0.6 0.6 1"/>
      </body>

      <body name="knuckle_left" pos="0.33 0.14 0">
        <joint name="steer_left" class="knuckle"/>
        <geom name="knuckle_left" class="knuckle"/>
        <body name="front_left">
          <joint name="front_left" class="wheel"/>
          <geom name="front_left" class="wheel"/>
          <geom name="front_left_visual" class="wheel_visual"/>
        </body>
      </body>
      <body name="knuckle_right" pos="0.33 -0.14 0">
        <joint name="steer_right" class="knuckle"/>
        <geom name="knuckle_right" class="knuckle"/>
        <body name="front_right">
          <joint name="front_right" class="wheel"/>
          <geom name="front_right" class="wheel"/>
          <geom name="front_right_visual" class="wheel_visual"/>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude name="chassis_front_left" body1="chassis" body2="front_left"/>
    <exclude name="chassis_front_right" body1="chassis" body2="front_right"/>
  </contact>

  <tendon>
    <!-- open differential: length (q_rl + q_rr) / 2; a tendon force T gives T / 2 to each wheel -->
    <fixed name="differential">
      <joint joint="rear_left" coef="0.5"/>
      <joint joint="rear_right" coef="0.5"/>
    </fixed>
  </tendon>

  <equality>
    <!-- Ackermann: delta = phi +- c phi^2 + 0.17998 phi^3 -+ 0.06506 phi^4, c = 0.14 / 0.33 -->
    <joint name="ackermann_left" joint1="steer_left" joint2="steering" solref="0.005 1"
           polycoef="0 1 0.42424242424242425 0.17998163452708907 -0.06505829646325514"/>
    <joint name="ackermann_right" joint1="steer_right" joint2="steering" solref="0.005 1"
           polycoef="0 1 -0.42424242424242425 0.17998163452708907 0.06505829646325514"/>
  </equality>

  <actuator>
    <motor name="drive" tendon="differential" gear="1" ctrlrange="-1.0 1.0"/>
    <motor name="steer" joint="steering" gear="1" ctrlrange="-0.5 0.5"/>
  </actuator>

  <sensor>
    <tendonvel name="drive_rate" tendon="differential"/>
    <jointpos name="steering_angle" joint="steering"/>
  </sensor>
</mujoco>
