<mujoco model="sam_a_rig">
  <include file="sam_a.xml"/>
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
    <geom type="box" size="0.8 0.1 0.05" pos="0.3 0 3.7" contype="0" conaffinity="0" rgba="0.5 0.5 0.55 1"/>
    <site name="pulley" pos="0 0 3.6" size="0.04" rgba="0.9 0.9 0.9 1"/>
    <site name="adjuster" pos="0.8 0 3.6" size="0.05" rgba="0.9 0.5 0.1 1"/>
    <body name="counterweight" pos="0.8 0 2.4">
      <joint name="counterweight" type="slide" axis="0 0 1" damping="2" frictionloss="0" range="-0.8 0.8" limited="true"/>
      <geom name="counterweight" type="cylinder" size="0.08 0.1" mass="15" contype="0" conaffinity="0" rgba="0.3 0.3 0.8 1"/>
      <site name="generator" pos="0 0 0.1" size="0.02"/>
    </body>
    <geom name="ring_upper_0" type="capsule" fromto="0.0769618454 -0.00796171804 2.1 0.0769618454 0.00796171804 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_1" type="capsule" fromto="0.0770362992 0.00720577534 2.1 0.073929791 0.0228232471 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_2" type="capsule" fromto="0.0741502913 0.0220963548 2.1 0.0680566562 0.0368076915 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_3" type="capsule" fromto="0.0684147293 0.0361377838 2.1 0.0595681422 0.049377637 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_4" type="capsule" fromto="0.0600500276 0.048790458 2.1 0.048790458 0.0600500276 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_5" type="capsule" fromto="0.049377637 0.0595681422 2.1 0.0361377838 0.0684147293 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_6" type="capsule" fromto="0.0368076915 0.0680566562 2.1 0.0220963548 0.0741502913 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_7" type="capsule" fromto="0.0228232471 0.073929791 2.1 0.00720577534 0.0770362992 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_8" type="capsule" fromto="0.00796171804 0.0769618454 2.1 -0.00796171804 0.0769618454 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_9" type="capsule" fromto="-0.00720577534 0.0770362992 2.1 -0.0228232471 0.073929791 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_10" type="capsule" fromto="-0.0220963548 0.0741502913 2.1 -0.0368076915 0.0680566562 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_11" type="capsule" fromto="-0.0361377838 0.0684147293 2.1 -0.049377637 0.0595681422 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_12" type="capsule" fromto="-0.048790458 0.0600500276 2.1 -0.0600500276 0.048790458 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_13" type="capsule" fromto="-0.0595681422 0.049377637 2.1 -0.0684147293 0.0361377838 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_14" type="capsule" fromto="-0.0680566562 0.0368076915 2.1 -0.0741502913 0.0220963548 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_15" type="capsule" fromto="-0.073929791 0.0228232471 2.1 -0.0770362992 0.00720577534 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_16" type="capsule" fromto="-0.0769618454 0.00796171804 2.1 -0.0769618454 -0.00796171804 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_17" type="capsule" fromto="-0.0770362992 -0.00720577534 2.1 -0.073929791 -0.0228232471 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_18" type="capsule" fromto="-0.0741502913 -0.0220963548 2.1 -0.0680566562 -0.0368076915 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_19" type="capsule" fromto="-0.0684147293 -0.0361377838 2.1 -0.0595681422 -0.049377637 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_20" type="capsule" fromto="-0.0600500276 -0.048790458 2.1 -0.048790458 -0.0600500276 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_21" type="capsule" fromto="-0.049377637 -0.0595681422 2.1 -0.0361377838 -0.0684147293 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_22" type="capsule" fromto="-0.0368076915 -0.0680566562 2.1 -0.0220963548 -0.0741502913 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_23" type="capsule" fromto="-0.0228232471 -0.073929791 2.1 -0.00720577534 -0.0770362992 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_24" type="capsule" fromto="-0.00796171804 -0.0769618454 2.1 0.00796171804 -0.0769618454 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_25" type="capsule" fromto="0.00720577534 -0.0770362992 2.1 0.0228232471 -0.073929791 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_26" type="capsule" fromto="0.0220963548 -0.0741502913 2.1 0.0368076915 -0.0680566562 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_27" type="capsule" fromto="0.0361377838 -0.0684147293 2.1 0.049377637 -0.0595681422 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_28" type="capsule" fromto="0.048790458 -0.0600500276 2.1 0.0600500276 -0.048790458 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_29" type="capsule" fromto="0.0595681422 -0.049377637 2.1 0.0684147293 -0.0361377838 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_30" type="capsule" fromto="0.0680566562 -0.0368076915 2.1 0.0741502913 -0.0220963548 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_31" type="capsule" fromto="0.073929791 -0.0228232471 2.1 0.0770362992 -0.00720577534 2.1" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_0" type="sphere" pos="0.0769618454 0 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_1" type="sphere" pos="0.0754830451 0.0150145112 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_2" type="sphere" pos="0.0711034737 0.0294520232 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_3" type="sphere" pos="0.0639914357 0.0427577104 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_4" type="sphere" pos="0.0544202428 0.0544202428 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_5" type="sphere" pos="0.0427577104 0.0639914357 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_6" type="sphere" pos="0.0294520232 0.0711034737 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_7" type="sphere" pos="0.0150145112 0.0754830451 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_8" type="sphere" pos="0 0.0769618454 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_9" type="sphere" pos="-0.0150145112 0.0754830451 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_10" type="sphere" pos="-0.0294520232 0.0711034737 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_11" type="sphere" pos="-0.0427577104 0.0639914357 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_12" type="sphere" pos="-0.0544202428 0.0544202428 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_13" type="sphere" pos="-0.0639914357 0.0427577104 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_14" type="sphere" pos="-0.0711034737 0.0294520232 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_15" type="sphere" pos="-0.0754830451 0.0150145112 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_16" type="sphere" pos="-0.0769618454 0 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_17" type="sphere" pos="-0.0754830451 -0.0150145112 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_18" type="sphere" pos="-0.0711034737 -0.0294520232 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_19" type="sphere" pos="-0.0639914357 -0.0427577104 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_20" type="sphere" pos="-0.0544202428 -0.0544202428 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_21" type="sphere" pos="-0.0427577104 -0.0639914357 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_22" type="sphere" pos="-0.0294520232 -0.0711034737 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_23" type="sphere" pos="-0.0150145112 -0.0754830451 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_24" type="sphere" pos="0 -0.0769618454 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_25" type="sphere" pos="0.0150145112 -0.0754830451 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_26" type="sphere" pos="0.0294520232 -0.0711034737 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_27" type="sphere" pos="0.0427577104 -0.0639914357 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_28" type="sphere" pos="0.0544202428 -0.0544202428 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_29" type="sphere" pos="0.0639914357 -0.0427577104 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_30" type="sphere" pos="0.0711034737 -0.0294520232 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_upper_face_31" type="sphere" pos="0.0754830451 -0.0150145112 2.1" size="0.01" contype="64" conaffinity="32" group="3" rgba="0.6 0.6 0.65 0" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_0" type="capsule" fromto="0.18490833 -0.0191288031 1.75 0.18490833 0.0191288031 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_1" type="capsule" fromto="0.185087212 0.0173125771 1.75 0.177623524 0.0548350741 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_2" type="capsule" fromto="0.178153297 0.0530886447 1.75 0.163512745 0.088434064 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_3" type="capsule" fromto="0.164373051 0.0868245454 1.75 0.143118264 0.118634582 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_4" type="capsule" fromto="0.14427604 0.117223828 1.75 0.117223828 0.14427604 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_5" type="capsule" fromto="0.118634582 0.143118264 1.75 0.0868245454 0.164373051 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_6" type="capsule" fromto="0.088434064 0.163512745 1.75 0.0530886447 0.178153297 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_7" type="capsule" fromto="0.0548350741 0.177623524 1.75 0.0173125771 0.185087212 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_8" type="capsule" fromto="0.0191288031 0.18490833 1.75 -0.0191288031 0.18490833 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_9" type="capsule" fromto="-0.0173125771 0.185087212 1.75 -0.0548350741 0.177623524 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_10" type="capsule" fromto="-0.0530886447 0.178153297 1.75 -0.088434064 0.163512745 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_11" type="capsule" fromto="-0.0868245454 0.164373051 1.75 -0.118634582 0.143118264 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_12" type="capsule" fromto="-0.117223828 0.14427604 1.75 -0.14427604 0.117223828 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_13" type="capsule" fromto="-0.143118264 0.118634582 1.75 -0.164373051 0.0868245454 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_14" type="capsule" fromto="-0.163512745 0.088434064 1.75 -0.178153297 0.0530886447 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_15" type="capsule" fromto="-0.177623524 0.0548350741 1.75 -0.185087212 0.0173125771 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_16" type="capsule" fromto="-0.18490833 0.0191288031 1.75 -0.18490833 -0.0191288031 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_17" type="capsule" fromto="-0.185087212 -0.0173125771 1.75 -0.177623524 -0.0548350741 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_18" type="capsule" fromto="-0.178153297 -0.0530886447 1.75 -0.163512745 -0.088434064 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_19" type="capsule" fromto="-0.164373051 -0.0868245454 1.75 -0.143118264 -0.118634582 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_20" type="capsule" fromto="-0.14427604 -0.117223828 1.75 -0.117223828 -0.14427604 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_21" type="capsule" fromto="-0.118634582 -0.143118264 1.75 -0.0868245454 -0.164373051 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_22" type="capsule" fromto="-0.088434064 -0.163512745 1.75 -0.0530886447 -0.178153297 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_23" type="capsule" fromto="-0.0548350741 -0.177623524 1.75 -0.0173125771 -0.185087212 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_24" type="capsule" fromto="-0.0191288031 -0.18490833 1.75 0.0191288031 -0.18490833 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_25" type="capsule" fromto="0.0173125771 -0.185087212 1.75 0.0548350741 -0.177623524 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_26" type="capsule" fromto="0.0530886447 -0.178153297 1.75 0.088434064 -0.163512745 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_27" type="capsule" fromto="0.0868245454 -0.164373051 1.75 0.118634582 -0.143118264 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_28" type="capsule" fromto="0.117223828 -0.14427604 1.75 0.14427604 -0.117223828 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_29" type="capsule" fromto="0.143118264 -0.118634582 1.75 0.164373051 -0.0868245454 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_30" type="capsule" fromto="0.163512745 -0.088434064 1.75 0.178153297 -0.0530886447 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom name="ring_lower_31" type="capsule" fromto="0.177623524 -0.0548350741 1.75 0.185087212 -0.0173125771 1.75" size="0.01" contype="4" conaffinity="8" group="2" rgba="0.6 0.6 0.65 1" friction="0.3 0.005 0.0001"/>
    <geom type="capsule" fromto="0.255 0 1.75 0.255 0 3.6" size="0.012" contype="0" conaffinity="0" rgba="0.5 0.5 0.55 1"/>
    <geom type="capsule" fromto="-0.128735757 0.220118388 1.75 -0.128735757 0.220118388 3.6" size="0.012" contype="0" conaffinity="0" rgba="0.5 0.5 0.55 1"/>
    <geom type="capsule" fromto="-0.125016509 -0.222251822 1.75 -0.125016509 -0.222251822 3.6" size="0.012" contype="0" conaffinity="0" rgba="0.5 0.5 0.55 1"/>
    <site name="rig_axis" pos="0 0 2.1" size="0.01"/>
  </worldbody>
  <equality>
    <weld name="base_clamp" body1="world" body2="base" active="false" solref="0.005 1"/>
  </equality>
  <tendon>
    <spatial name="tether" limited="true" range="0 3.2" solreflimit="0.004 1" width="0.006" rgba="0.9 0.9 0.2 1">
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
    <key name="hover" qpos="0 0 1.5 1 0 0 0 8.33224873e-19 0.592494978 -0.604652695 0.895282744 0 0 0 0 0 0 0 8.33224873e-19 0.592494978 -0.604652695 0.895282744 0 0 0 0 0 0 0 -8.54375859e-18 0.038477668 -2.8594816e-05" ctrl="16.1311623 14.2271151 12.3230679 12.3230679 14.2271151 16.1311623 0 0.6 -0.6 0.9 0 0 0.6 -0.6 0.9 0 0 0 0 0" act="16.1311623 14.2271151 12.3230679 12.3230679 14.2271151 16.1311623"/>
  </keyframe>
</mujoco>
