<mujoco model="sam_a">
  <default>
    <default class="sam_a">
      <geom contype="0" conaffinity="0" group="1" density="0"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="1" mass="0"/>
      </default>
      <default class="robot">
        <geom contype="2" conaffinity="1" group="2" mass="0" friction="1 0.02 0.001"/>
      </default>
      <default class="gear">
        <geom contype="2" conaffinity="17" group="2" mass="0" friction="1 0.02 0.001"/>
      </default>
      <default class="link">
        <geom type="capsule" contype="2" conaffinity="1" group="2" mass="0" rgba="0.85 0.85 0.88 1"/>
      </default>
      <default class="fingertip">
        <geom type="capsule" size="0.011" contype="2" conaffinity="1" group="2" mass="0" condim="4" friction="2 0.02 0.001" solref="0.004 1" rgba="0.1 0.1 0.1 1"/>
      </default>
      <default class="arm">
        <joint type="hinge" limited="true" damping="0.05" armature="0.002"/>
        <position kp="150" kv="1" forcelimited="true"/>
      </default>
      <default class="head">
        <joint type="hinge" limited="true" damping="0.02" armature="0.001"/>
        <position kp="8" kv="0.2" forcelimited="true" forcerange="-2.5 2.5"/>
      </default>
      <default class="finger">
        <joint type="hinge" limited="true" range="-0.1 1.6" stiffness="0.05" springref="0" damping="0.004" armature="0.0001"/>
      </default>
      <default class="rotor">
        <general dyntype="filter" dynprm="0.05" gaintype="fixed" gainprm="1" biastype="none" ctrllimited="true" ctrlrange="0 54.5"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="base" childclass="sam_a" pos="0 0 1">
      <freejoint name="base"/>
      <inertial pos="0 0 -0.04" mass="9.5" diaginertia="0.47 0.47 0.87"/>
      <geom name="hub" class="robot" type="box" size="0.2 0.2 0.06" pos="0 0 -0.04" rgba="0.15 0.15 0.15 1"/>
      <geom class="robot" type="cylinder" size="0.14 0.04" pos="0 0 -0.14" rgba="0.3 0.3 0.3 1"/>
      <geom class="visual" type="capsule" fromto="0 0 0 0.490603391 0.28325 0" size="0.02" rgba="0.2 0.2 0.2 1"/>
      <geom class="visual" type="cylinder" size="0.27 0.004" pos="0.490603391 0.28325 0.05" rgba="0.8 0.3 0.3 0.25"/>
      <site name="rotor0" pos="0.490603391 0.28325 0" size="0.02" rgba="1 0 0 1"/>
      <geom class="visual" type="capsule" fromto="0 0 0 0 0.5665 0" size="0.02" rgba="0.2 0.2 0.2 1"/>
      <geom class="visual" type="cylinder" size="0.27 0.004" pos="0 0.5665 0.05" rgba="0.8 0.3 0.3 0.25"/>
      <site name="rotor1" pos="0 0.5665 0" size="0.02" rgba="0 0 1 1"/>
      <geom class="visual" type="capsule" fromto="0 0 0 -0.490603391 0.28325 0" size="0.02" rgba="0.2 0.2 0.2 1"/>
      <geom class="visual" type="cylinder" size="0.27 0.004" pos="-0.490603391 0.28325 0.05" rgba="0.6 0.6 0.6 0.25"/>
      <site name="rotor2" pos="-0.490603391 0.28325 0" size="0.02" rgba="1 0 0 1"/>
      <geom class="visual" type="capsule" fromto="0 0 0 -0.490603391 -0.28325 0" size="0.02" rgba="0.2 0.2 0.2 1"/>
      <geom class="visual" type="cylinder" size="0.27 0.004" pos="-0.490603391 -0.28325 0.05" rgba="0.6 0.6 0.6 0.25"/>
      <site name="rotor3" pos="-0.490603391 -0.28325 0" size="0.02" rgba="0 0 1 1"/>
      <geom class="visual" type="capsule" fromto="0 0 0 0 -0.5665 0" size="0.02" rgba="0.2 0.2 0.2 1"/>
      <geom class="visual" type="cylinder" size="0.27 0.004" pos="0 -0.5665 0.05" rgba="0.6 0.6 0.6 0.25"/>
      <site name="rotor4" pos="0 -0.5665 0" size="0.02" rgba="1 0 0 1"/>
      <geom class="visual" type="capsule" fromto="0 0 0 0.490603391 -0.28325 0" size="0.02" rgba="0.2 0.2 0.2 1"/>
      <geom class="visual" type="cylinder" size="0.27 0.004" pos="0.490603391 -0.28325 0.05" rgba="0.6 0.6 0.6 0.25"/>
      <site name="rotor5" pos="0.490603391 -0.28325 0" size="0.02" rgba="0 0 1 1"/>
      <geom class="gear" type="capsule" fromto="0.15 0.2 -0.08 0.2 0.3 -0.45" size="0.012" rgba="0.4 0.4 0.4 1"/>
      <geom class="gear" type="capsule" fromto="-0.15 0.2 -0.08 -0.2 0.3 -0.45" size="0.012" rgba="0.4 0.4 0.4 1"/>
      <geom class="gear" type="capsule" fromto="0.15 -0.2 -0.08 0.2 -0.3 -0.45" size="0.012" rgba="0.4 0.4 0.4 1"/>
      <geom class="gear" type="capsule" fromto="-0.15 -0.2 -0.08 -0.2 -0.3 -0.45" size="0.012" rgba="0.4 0.4 0.4 1"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <site name="body_origin" pos="0 0 0" size="0.005"/>
      <site name="tether_attach" pos="0 0 0.1" size="0.015"/>
      <body name="left_arm_base" pos="0 0.18 -0.22" quat="0 -0.707106781 0.707106781 0">
        <inertial pos="0 0 -0.06" mass="2" diaginertia="0.00406666667 0.00333333333 0.00406666667"/>
        <geom class="visual" type="box" size="0.05 0.06 0.05" pos="0 0 -0.06" rgba="0.3 0.3 0.35 1"/>
        <body name="left_link1" pos="0 0 0" quat="0.5 -0.5 0.5 -0.5">
          <inertial pos="0 0 0" mass="0.08" diaginertia="4.8e-05 4.8e-05 4.8e-05"/>
          <joint name="left_q1" class="arm" pos="0 0 0" axis="0 -1 0" range="-1.1471975 1.1471975"/>
          <body name="left_link2" pos="0 -0.11 0" quat="0.707106781 0 0 -0.707106781">
            <inertial pos="-0.055 0 0" mass="0.12" diaginertia="5.4e-05 0.000148 0.000148"/>
            <joint name="left_q2" class="arm" pos="-0.11 0 0" axis="0 0 1" range="-0.1 1.6707963"/>
            <geom class="link" fromto="-0.11 0 0 0 0 0" size="0.022"/>
            <body name="left_link3" pos="0.14 0 0" quat="1 0 0 0">
              <inertial pos="-0.07 0 0" mass="0.14" diaginertia="6.3e-05 0.000260166667 0.000260166667"/>
              <joint name="left_q3" class="arm" pos="-0.14 0 0" axis="0 0 1" range="-1.6707963 0.1"/>
              <geom class="link" fromto="-0.14 0 0 0 0 0" size="0.022"/>
              <body name="left_link4" pos="0 0 0" quat="0.5 0.5 0.5 0.5">
                <inertial pos="0 0 0.1" mass="0.16" diaginertia="0.000366333333 0.000366333333 5e-05"/>
                <joint name="left_q4" class="arm" pos="0 0 0" axis="0 1 0" range="-0.1 1.6707963"/>
                <geom class="link" fromto="0 0 0.02 0 0 0.16" size="0.02"/>
                <body name="left_link5" pos="0 0 0.22" quat="1 0 0 0">
                  <inertial pos="0 0 0" mass="0.344" diaginertia="0.000991666667 0.00118125 0.000282916667"/>
                  <joint name="left_q5" class="arm" pos="0 0 -0.22" axis="0 0 1" range="-3.24159265 3.24159265"/>
                  <site name="left_palm" pos="0 0 0" size="0.012" rgba="1 0.2 0.2 1"/>
                  <geom name="left_palm" class="robot" type="box" size="0.045 0.04 0.03" pos="0 0 -0.03" rgba="0.2 0.2 0.2 1"/>
                  <site name="left_palm_site" pos="0 0 0" size="0.01" rgba="1 0 0 1"/>
                  <site name="left_grasp_site" pos="0 0 0.05" size="0.008" rgba="0 1 0 0.5"/>
                  <body name="left_thumb_1" pos="-0.045 0 0">
                    <inertial pos="0 0 0.0225" mass="0.001" diaginertia="2e-06 2e-06 5e-07"/>
                    <joint name="left_thumb_1" class="finger" axis="0 1 0"/>
                    <geom class="fingertip" fromto="0 0 0 0 0 0.045"/>
                    <body name="left_thumb_2" pos="0 0 0.045">
                      <inertial pos="0 0 0.0225" mass="0.001" diaginertia="2e-06 2e-06 5e-07"/>
                      <joint name="left_thumb_2" class="finger" axis="0 1 0"/>
                      <geom class="fingertip" fromto="0 0 0 0 0 0.045"/>
                    </body>
                  </body>
                  <body name="left_index_1" pos="0.045 0.022 0">
                    <inertial pos="0 0 0.0225" mass="0.001" diaginertia="2e-06 2e-06 5e-07"/>
                    <joint name="left_index_1" class="finger" axis="0 -1 0"/>
                    <geom class="fingertip" fromto="0 0 0 0 0 0.045"/>
                    <body name="left_index_2" pos="0 0 0.045">
                      <inertial pos="0 0 0.0225" mass="0.001" diaginertia="2e-06 2e-06 5e-07"/>
                      <joint name="left_index_2" class="finger" axis="0 -1 0"/>
                      <geom class="fingertip" fromto="0 0 0 0 0 0.045"/>
                    </body>
                  </body>
                  <body name="left_ring_1" pos="0.045 -0.022 0">
                    <inertial pos="0 0 0.0225" mass="0.001" diaginertia="2e-06 2e-06 5e-07"/>
                    <joint name="left_ring_1" class="finger" axis="0 -1 0"/>
                    <geom class="fingertip" fromto="0 0 0 0 0 0.045"/>
                    <body name="left_ring_2" pos="0 0 0.045">
                      <inertial pos="0 0 0.0225" mass="0.001" diaginertia="2e-06 2e-06 5e-07"/>
                      <joint name="left_ring_2" class="finger" axis="0 -1 0"/>
                      <geom class="fingertip" fromto="0 0 0 0 0 0.045"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_arm_base" pos="0 -0.18 -0.22" quat="0 -0.707106781 0.707106781 0">
        <inertial pos="0 0 -0.06" mass="2" diaginertia="0.00406666667 0.00333333333 0.00406666667"/>
        <geom class="visual" type="box" size="0.05 0.06 0.05" pos="0 0 -0.06" rgba="0.3 0.3 0.35 1"/>
        <body name="right_link1" pos="0 0 0" quat="0.5 -0.5 0.5 -0.5">
          <inertial pos="0 0 0" mass="0.08" diaginertia="4.8e-05 4.8e-05 4.8e-05"/>
          <joint name="right_q1" class="arm" pos="0 0 0" axis="0 -1 0" range="-1.1471975 1.1471975"/>
          <body name="right_link2" pos="0 -0.11 0" quat="0.707106781 0 0 -0.707106781">
            <inertial pos="-0.055 0 0" mass="0.12" diaginertia="5.4e-05 0.000148 0.000148"/>
            <joint name="right_q2" class="arm" pos="-0.11 0 0" axis="0 0 1" range="-0.1 1.6707963"/>
            <geom class="link" fromto="-0.11 0 0 0 0 0" size="0.022"/>
            <body name="right_link3" pos="0.14 0 0" quat="1 0 0 0">
              <inertial pos="-0.07 0 0" mass="0.14" diaginertia="6.3e-05 0.000260166667 0.000260166667"/>
              <joint name="right_q3" class="arm" pos="-0.14 0 0" axis="0 0 1" range="-1.6707963 0.1"/>
              <geom class="link" fromto="-0.14 0 0 0 0 0" size="0.022"/>
              <body name="right_link4" pos="0 0 0" quat="0.5 0.5 0.5 0.5">
                <inertial pos="0 0 0.1" mass="0.16" diaginertia="0.000366333333 0.000366333333 5e-05"/>
                <joint name="right_q4" class="arm" pos="0 0 0" axis="0 1 0" range="-0.1 1.6707963"/>
                <geom class="link" fromto="0 0 0.02 0 0 0.16" size="0.02"/>
                <body name="right_link5" pos="0 0 0.22" quat="1 0 0 0">
                  <inertial pos="0 0 0" mass="0.344" diaginertia="0.000991666667 0.00118125 0.000282916667"/>
                  <joint name="right_q5" class="arm" pos="0 0 -0.22" axis="0 0 1" range="-3.24159265 3.24159265"/>
                  <site name="right_palm" pos="0 0 0" size="0.012" rgba="1 0.2 0.2 1"/>
                  <geom name="right_palm" class="robot" type="box" size="0.045 0.04 0.03" pos="0 0 -0.03" rgba="0.2 0.2 0.2 1"/>
                  <site name="right_palm_site" pos="0 0 0" size="0.01" rgba="1 0 0 1"/>
                  <site name="right_grasp_site" pos="0 0 0.05" size="0.008" rgba="0 1 0 0.5"/>
                  <body name="right_thumb_1" pos="-0.045 0 0">
                    <inertial pos="0 0 0.0225" mass="0.001" diaginertia="2e-06 2e-06 5e-07"/>
                    <joint name="right_thumb_1" class="finger" axis="0 1 0"/>
                    <geom class="fingertip" fromto="0 0 0 0 0 0.045"/>
                    <body name="right_thumb_2" pos="0 0 0.045">
                      <inertial pos="0 0 0.0225" mass="0.001" diaginertia="2e-06 2e-06 5e-07"/>
                      <joint name="right_thumb_2" class="finger" axis="0 1 0"/>
                      <geom class="fingertip" fromto="0 0 0 0 0 0.045"/>
                    </body>
                  </body>
                  <body name="right_index_1" pos="0.045 0.022 0">
                    <inertial pos="0 0 0.0225" mass="0.001" diaginertia="2e-06 2e-06 5e-07"/>
                    <joint name="right_index_1" class="finger" axis="0 -1 0"/>
                    <geom class="fingertip" fromto="0 0 0 0 0 0.045"/>
                    <body name="right_index_2" pos="0 0 0.045">
                      <inertial pos="0 0 0.0225" mass="0.001" diaginertia="2e-06 2e-06 5e-07"/>
                      <joint name="right_index_2" class="finger" axis="0 -1 0"/>
                      <geom class="fingertip" fromto="0 0 0 0 0 0.045"/>
                    </body>
                  </body>
                  <body name="right_ring_1" pos="0.045 -0.022 0">
                    <inertial pos="0 0 0.0225" mass="0.001" diaginertia="2e-06 2e-06 5e-07"/>
                    <joint name="right_ring_1" class="finger" axis="0 -1 0"/>
                    <geom class="fingertip" fromto="0 0 0 0 0 0.045"/>
                    <body name="right_ring_2" pos="0 0 0.045">
                      <inertial pos="0 0 0.0225" mass="0.001" diaginertia="2e-06 2e-06 5e-07"/>
                      <joint name="right_ring_2" class="finger" axis="0 -1 0"/>
                      <geom class="fingertip" fromto="0 0 0 0 0 0.045"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="head_base" pos="0.08 0 -0.2" quat="0 0.707106781 0.707106781 0">
        <inertial pos="0 0 0.03" mass="0.6" diaginertia="0.00082 0.00082 0.00064"/>
        <geom class="visual" type="box" size="0.035 0.035 0.04" pos="0 0 0.03" rgba="0.25 0.25 0.3 1"/>
        <body name="head_link1" pos="0 0 0.056" quat="0.5 0.5 0.5 0.5">
          <inertial pos="0 0 0" mass="0.4" diaginertia="0.0002904 0.0002904 0.0002904"/>
          <joint name="head_q1" class="head" pos="0 -0.056 0" axis="0 1 0" range="-1.62 1.62"/>
          <body name="head_link2" pos="0.0815750029 0.046706733 0" quat="0.966389978 0 0 0.257080552">
            <inertial pos="-0.02 0 0" mass="0.5" diaginertia="0.00193333333 0.000533333333 0.00193333333"/>
            <joint name="head_q2" class="head" pos="-0.094 0 0" axis="0 0 1" range="-1.62 1.62"/>
            <geom class="link" type="box" size="0.03 0.04 0.09" pos="-0.02 0 0" rgba="0.15 0.15 0.18 1"/>
            <camera name="left_eye" pos="0.012 0 0.0315" xyaxes="0 0 -1 0 -1 0" fovy="54"/>
            <camera name="right_eye" pos="0.012 0 -0.0315" xyaxes="0 0 -1 0 -1 0" fovy="54"/>
            <site name="head_camera" pos="0.012 0 0" size="0.01" rgba="0 0 1 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="left_synergy"><joint joint="left_thumb_1" coef="1"/> <joint joint="left_thumb_2" coef="1"/> <joint joint="left_index_1" coef="1"/> <joint joint="left_index_2" coef="1"/> <joint joint="left_ring_1" coef="1"/> <joint joint="left_ring_2" coef="1"/></fixed>
    <fixed name="right_synergy"><joint joint="right_thumb_1" coef="1"/> <joint joint="right_thumb_2" coef="1"/> <joint joint="right_index_1" coef="1"/> <joint joint="right_index_2" coef="1"/> <joint joint="right_ring_1" coef="1"/> <joint joint="right_ring_2" coef="1"/></fixed>
  </tendon>
  <actuator>
    <general name="rotor0" class="rotor" site="rotor0" gear="0 0 1 0 0 -0.035"/>
    <general name="rotor1" class="rotor" site="rotor1" gear="0 0 1 0 0 0.035"/>
    <general name="rotor2" class="rotor" site="rotor2" gear="0 0 1 0 0 -0.035"/>
    <general name="rotor3" class="rotor" site="rotor3" gear="0 0 1 0 0 0.035"/>
    <general name="rotor4" class="rotor" site="rotor4" gear="0 0 1 0 0 -0.035"/>
    <general name="rotor5" class="rotor" site="rotor5" gear="0 0 1 0 0 0.035"/>
    <position name="left_q1" class="arm" joint="left_q1" kp="300" kv="2" ctrlrange="-1.2471975 1.2471975" forcerange="-16 16"/>
    <position name="left_q2" class="arm" joint="left_q2" kp="150" kv="1.6" ctrlrange="-0.2 1.7707963" forcerange="-20 20"/>
    <position name="left_q3" class="arm" joint="left_q3" kp="150" kv="1.2" ctrlrange="-1.7707963 0.2" forcerange="-16 16"/>
    <position name="left_q4" class="arm" joint="left_q4" kp="150" kv="0.8" ctrlrange="-0.2 1.7707963" forcerange="-14 14"/>
    <position name="left_q5" class="arm" joint="left_q5" kp="20" kv="0.05" ctrlrange="-3.34159265 3.34159265" forcerange="-8 8"/>
    <position name="right_q1" class="arm" joint="right_q1" kp="300" kv="2" ctrlrange="-1.2471975 1.2471975" forcerange="-16 16"/>
    <position name="right_q2" class="arm" joint="right_q2" kp="150" kv="1.6" ctrlrange="-0.2 1.7707963" forcerange="-20 20"/>
    <position name="right_q3" class="arm" joint="right_q3" kp="150" kv="1.2" ctrlrange="-1.7707963 0.2" forcerange="-16 16"/>
    <position name="right_q4" class="arm" joint="right_q4" kp="150" kv="0.8" ctrlrange="-0.2 1.7707963" forcerange="-14 14"/>
    <position name="right_q5" class="arm" joint="right_q5" kp="20" kv="0.05" ctrlrange="-3.34159265 3.34159265" forcerange="-8 8"/>
    <position name="head_q1" class="head" joint="head_q1" ctrlrange="-1.57 1.57"/>
    <position name="head_q2" class="head" joint="head_q2" ctrlrange="-1.57 1.57"/>
    <position name="left_hand" tendon="left_synergy" kp="2" kv="0.02" ctrlrange="0 8.4" forcelimited="true" forcerange="-0.37 0.37"/>
    <position name="right_hand" tendon="right_synergy" kp="2" kv="0.02" ctrlrange="0 8.4" forcelimited="true" forcerange="-0.37 0.37"/>
  </actuator>
  <sensor>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accelerometer" site="imu"/>
    <framepos name="body_pos" objtype="site" objname="body_origin"/>
    <framequat name="body_quat" objtype="site" objname="body_origin"/>
  </sensor>
</mujoco>
