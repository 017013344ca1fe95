<mujoco model="sam_a_free">
  <include file="sam_a_norod.xml"/>
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="3"/>
  <compiler angle="radian" autolimits="true"/>
  <statistic center="0 0 1.4" extent="2.5"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <default>
    <default class="prop">
      <geom contype="1" conaffinity="19" condim="4" friction="0.9 0.02 0.001" rgba="0.75 0.55 0.35 1"/>
    </default>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.27 0.3" rgb2="0.35 0.37 0.4" width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1"/>
  </asset>
  <worldbody>
    <light pos="0 0 6" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="10 10 0.1" material="grid" contype="16" conaffinity="1"/>
    <camera name="chase" pos="2.6 -2.6 2.4" xyaxes="0.707 0.707 0 -0.3 0.3 0.9" fovy="50"/>
  </worldbody>
  <equality>
    <weld name="base_clamp" body1="world" body2="base" active="false" solref="0.005 1"/>
  </equality>
  <keyframe>
    <key name="hover" qpos="0 0 1.5 1 0 0 0 8.33224873e-19 0.592494978 -0.604652695 0.895282744 0 0 0 0 0 0 0 8.33224873e-19 0.592494978 -0.604652695 0.895282744 0 0 0 0 0 0 0 -8.54375859e-18 0.038477668" ctrl="29.2085472 27.3045 25.4004528 25.4004528 27.3045 29.2085472 0 0.6 -0.6 0.9 0 0 0.6 -0.6 0.9 0 0 0 0 0" act="29.2085472 27.3045 25.4004528 25.4004528 27.3045 29.2085472"/>
  </keyframe>
</mujoco>
