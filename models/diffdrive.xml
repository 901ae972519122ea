<!--
  Pioneer-3DX-like differential-drive robot (wmrsim "diffdrive").

  Frame: the root body's origin is the axle midpoint P (DESIGN.md), at wheel-axle height, x forward,
  y left, z up. wmrsim attaches this model to an arena and adds the free joint to the attachment
  frame, so the free joint's velocities are those of P.

  Mass budget (kg): chassis 7.0, battery 1.0 (its centre 8 cm ahead of P), caster 0.05,
  wheels 2 x 0.45: total 8.95 kg, centre of mass about 4 cm ahead of the axle (d != 0).
  Wheels: radius 0.0975 m, width 0.04 m, half track b = 0.19 m. Torque motors saturate at
  0.5 N m per wheel, enough for about 1.0 m/s^2 straight-line acceleration.
  The front caster is a frictionless sphere (condim 1): it carries weight and never fights the motion.
-->
<mujoco model="diffdrive">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="wheel">
      <joint type="hinge" axis="0 1 0" damping="0.002"/>
      <!-- the tyre that touches the floor: an ellipsoid, so each wheel has one contact point.
           solref 0.005 s (MuJoCo's default is 0.02 s): MuJoCo stabilizes the rolling constraint
           with a reference acceleration -b * slip, b = 2 / (dmax * timeconst), and its constraint
           acceleration J qacc leaves out Jdot qvel, which on a turning wheel is v * omega
           sideways. So a turning wheel slides outward at v omega dmax timeconst / 2: 0.86 mm/s at
           0.3 m/s on a 1 m circle with 0.02 s, a numerical slip with no tyre physics behind it.
           0.005 s (5 physics steps) cuts it to a quarter. -->
      <geom type="ellipsoid" size="0.0975 0.02 0.0975" condim="3" friction="1.0 0.005 0.0001"
            solref="0.005 1" priority="1" group="3" rgba="0.1 0.1 0.1 1"/>
      <default class="wheel_visual">
        <geom type="cylinder" size="0.0975 0.02" euler="1.5707963267948966 0 0" mass="0"
              contype="0" conaffinity="0" group="1" rgba="0.1 0.1 0.1 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="chassis">
      <!-- chassis shell: centre 4 cm ahead of P, raised so that it clears the floor -->
      <geom name="chassis" type="box" size="0.2 0.135 0.09" pos="0.03 0 0.06" mass="7.0"
            rgba="0.75 0.1 0.1 1"/>
      <geom name="battery" type="box" size="0.06 0.1 0.03" pos="0.08 0 0.0" mass="1.0"
            rgba="0.2 0.2 0.2 1" contype="0" conaffinity="0"/>
      <!-- passive front caster (seed 003 Fig. 1): a frictionless ball touching the floor; priority 3
           keeps it frictionless on a scenario's surface too (the floor then has priority 2) -->
      <geom name="caster" type="sphere" size="0.03" pos="0.17 0 -0.0675" mass="0.05" condim="1"
            friction="0 0 0" priority="3" rgba="0.6 0.6 0.6 1"/>
      <site name="reference_point" pos="0 0 0" size="0.01" rgba="1 1 0 1"/>
      <site name="heading" pos="0.25 0 0.15" size="0.01" rgba="0 1 0 1"/>
      <camera name="tracking" mode="trackcom" pos="-1.6 0 1.0" xyaxes="0 -1 0 0.53 0 0.85"/>

      <body name="wheel_left" pos="0 0.19 0">
        <joint name="wheel_left" class="wheel"/>
        <geom name="wheel_left" class="wheel" mass="0.45"/>
        <geom name="wheel_left_visual" class="wheel_visual"/>
      </body>
      <body name="wheel_right" pos="0 -0.19 0">
        <joint name="wheel_right" class="wheel"/>
        <geom name="wheel_right" class="wheel" mass="0.45"/>
        <geom name="wheel_right_visual" class="wheel_visual"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="wheel_left" joint="wheel_left" gear="1" ctrlrange="-0.5 0.5"/>
    <motor name="wheel_right" joint="wheel_right" gear="1" ctrlrange="-0.5 0.5"/>
  </actuator>

  <sensor>
    <jointvel name="wheel_left_rate" joint="wheel_left"/>
    <jointvel name="wheel_right_rate" joint="wheel_right"/>
  </sensor>
</mujoco>
