<mujoco model="sam_a_crane">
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
    <body name="crane" mocap="true" pos="0 0 3.6">
      <geom type="box" size="0.6 0.12 0.06" pos="0.3 0 0.1" contype="0" conaffinity="0" rgba="0.9 0.7 0.1 1"/>
      <site name="pulley" pos="0 0 0" size="0.04" rgba="0.9 0.9 0.9 1"/>
      <site name="adjuster" pos="0.8 0 0" size="0.05" rgba="0.9 0.5 0.1 1"/>
      <body name="counterweight" pos="0.8 0 -1.2">
        <joint name="counterweight" type="slide" axis="0 0 1" damping="2" frictionloss="0" range="-0.8 0.8" limited="true"/>
        <geom name="counterweight" type="cylinder" size="0.08 0.1" mass="15" contype="0" conaffinity="0" rgba="0.3 0.3 0.8 1"/>
        <site name="generator" pos="0 0 0.1" size="0.02"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <weld name="base_clamp" body1="world" body2="base" active="false" solref="0.005 1"/>
  </equality>
  <tendon>
    <spatial name="tether" limited="true" range="0 3.9" solreflimit="0.004 1" width="0.006" rgba="0.9 0.9 0.2 1">
      <site site="tether_attach"/>
      <site site="pulley"/>
      <site site="adjuster"/>
      <pulley divisor="1"/>
      <site site="adjuster"/>
      <site site="generator"/>
    </spatial>
  </tendon>
  <sensor>
    <tendonlimitfrc name="tether_tension" tendon="tether"/>
    <tendonpos name="tether_length" tendon="tether"/>
  </sensor>
  <keyframe>
    <key name="hover" qpos="0 0 1.5 1 0 0 0 8.33224873e-19 0.592494978 -0.604652695 0.895282744 0 0 0 0 0 0 0 8.33224873e-19 0.592494978 -0.604652695 0.895282744 0 0 0 0 0 0 0 -8.54375859e-18 0.038477668 -3.33274885e-05" ctrl="4.68489888 2.78085166 0.876804447 0.876804447 2.78085166 4.68489888 0 0.6 -0.6 0.9 0 0 0.6 -0.6 0.9 0 0 0 0 0" act="4.68489888 2.78085166 0.876804447 0.876804447 2.78085166 4.68489888"/>
  </keyframe>
</mujoco>
