<!-- The flat arena every wmrsim world starts from: floor, lights, a top-down camera and the
     simulation options. Robots and markers are attached to it by wmrsim.world. -->
<mujoco model="arena">
  <option timestep="0.001" integrator="RK4" cone="elliptic" impratio="10"/>
  <visual>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.35 0.35 0.35" specular="0.05 0.05 0.05"/>
    <global offwidth="1280" offheight="960"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.72 0.74 0.77"
             width="512" height="512" mark="edge" markrgb="0.5 0.5 0.5"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0.05"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 6" dir="0 0 -1" directional="true" diffuse="0.4 0.4 0.4" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" size="20 20 0.1" material="grid" condim="3" friction="1 0.005 0.0001"/>
    <camera name="top_down" pos="0 0 7" xyaxes="1 0 0 0 1 0" fovy="50"/>
  </worldbody>
</mujoco>
