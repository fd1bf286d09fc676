<mujoco model="grasp">
  <!-- Grasping task of the Tendency RL paper (App. C.3), from primitives. The arm has the UR5e's kinematics:
       link offsets, joint axes, names, limits, inertias and position gains as in MuJoCo Menagerie's
       universal_robots_ur5e/ur5e.xml, with capsules in place of its meshes (mesh robots render at ~70 fps
       here, primitives at thousands). A two-finger gripper with a depth camera between the fingers sits on
       the flange. Everything is named; shadows and multisampling are off. -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="64" offheight="64"/>
    <map znear="0.01" zfar="3"/>
  </visual>
  <default>
    <joint axis="0 1 0" range="-6.28319 6.28319"/>
    <position ctrlrange="-6.2831 6.2831"/>
    <default class="size3">
      <joint armature="0.1" damping="200"/>
      <position kp="3500" forcerange="-150 150"/>
      <default class="size3_limited">
        <joint range="-3.1415 3.1415"/>
        <position ctrlrange="-3.1415 3.1415"/>
      </default>
    </default>
    <default class="size1">
      <joint armature="0.1" damping="15"/>
      <position kp="3000" forcerange="-28 28"/>
    </default>
    <default class="link">
      <geom type="capsule" material="link" contype="0" conaffinity="0"/>
    </default>
  </default>
  <asset>
    <material name="floor" rgba="0.55 0.55 0.55 1"/>
    <material name="link" rgba="0.49 0.678 0.8 1"/>
    <material name="finger" rgba="0.2 0.2 0.2 1"/>
    <material name="cube" rgba="0.9 0.3 0.1 1"/>
  </asset>
  <worldbody>
    <light name="top_light" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="1.5 1.5 1.5" material="floor"/>
    <body name="base" quat="1 0 0 1">
      <inertial mass="4.0" pos="0 0 0" diaginertia="0.00443333156 0.00443333156 0.0072"/>
      <geom name="base_geom" class="link" type="cylinder" size="0.06 0.04" pos="0 0 0.04"/>
      <body name="shoulder_link" pos="0 0 0.163">
        <inertial mass="3.7" pos="0 0 0" diaginertia="0.0102675 0.0102675 0.00666"/>
        <joint name="shoulder_pan_joint" class="size3" axis="0 0 1"/>
        <geom name="shoulder_geom" class="link" size="0.06 0.06" pos="0 0 -0.04"/>
        <body name="upper_arm_link" pos="0 0.138 0" quat="1 0 1 0">
          <inertial mass="8.393" pos="0 0 0.2125" diaginertia="0.133886 0.133886 0.0151074"/>
          <joint name="shoulder_lift_joint" class="size3"/>
          <geom name="upper_arm_geom" class="link" size="0.05 0.2" pos="0 0 0.2"/>
          <body name="forearm_link" pos="0 -0.131 0.425">
            <inertial mass="2.275" pos="0 0 0.196" diaginertia="0.0311796 0.0311796 0.004095"/>
            <joint name="elbow_joint" class="size3_limited"/>
            <geom name="forearm_geom" class="link" size="0.038 0.19" pos="0 0 0.2"/>
            <body name="wrist_1_link" pos="0 0 0.392" quat="1 0 1 0">
              <inertial mass="1.219" pos="0 0.127 0" diaginertia="0.0025599 0.0025599 0.0021942"/>
              <joint name="wrist_1_joint" class="size1"/>
              <geom name="wrist_1_geom" class="link" size="0.04 0.07" pos="0 0.05 0" quat="1 1 0 0"/>
              <body name="wrist_2_link" pos="0 0.127 0">
                <inertial mass="1.219" pos="0 0 0.1" diaginertia="0.0025599 0.0025599 0.0021942"/>
                <joint name="wrist_2_joint" axis="0 0 1" class="size1"/>
                <geom name="wrist_2_geom" class="link" size="0.04 0.06" pos="0 0 0.04"/>
                <body name="wrist_3_link" pos="0 0 0.1">
                  <inertial mass="0.1889" pos="0 0.0771683 0" quat="1 0 0 1"
                      diaginertia="0.000132134 9.90863e-05 9.90863e-05"/>
                  <joint name="wrist_3_joint" class="size1"/>
                  <geom name="flange_geom" class="link" type="cylinder" size="0.04 0.02" pos="0 0.08 0" quat="1 1 0 0"/>
                  <!-- gripper: its z axis is the approach direction (the flange's y axis) -->
                  <body name="gripper" pos="0 0.1 0" quat="-1 1 0 0">
                    <geom name="palm_geom" type="box" size="0.05 0.02 0.015" material="finger" mass="0.3"/>
                    <site name="tcp" pos="0 0 0.1"/>
                    <camera name="depth_cam" pos="0 0 0.02" xyaxes="1 0 0 0 -1 0" fovy="70"/>
                    <body name="finger_left" pos="0.045 0 0.06">
                      <joint name="finger_left_joint" type="slide" axis="-1 0 0" range="0 0.04" damping="5"/>
                      <geom name="finger_left_geom" type="box" size="0.006 0.015 0.045" material="finger"
                          friction="2 0.01 0.001" mass="0.05"/>
                    </body>
                    <body name="finger_right" pos="-0.045 0 0.06">
                      <joint name="finger_right_joint" type="slide" axis="1 0 0" range="0 0.04" damping="5"/>
                      <geom name="finger_right_geom" type="box" size="0.006 0.015 0.045" material="finger"
                          friction="2 0.01 0.001" mass="0.05"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="cube" pos="0.5 0 0.025">
      <freejoint name="cube_free"/>
      <geom name="cube_geom" type="box" size="0.025 0.025 0.025" material="cube" mass="0.1" friction="2 0.01 0.001"/>
    </body>
  </worldbody>
  <actuator>
    <position class="size3" name="shoulder_pan" joint="shoulder_pan_joint"/>
    <position class="size3" name="shoulder_lift" joint="shoulder_lift_joint"/>
    <position class="size3_limited" name="elbow" joint="elbow_joint"/>
    <position class="size1" name="wrist_1" joint="wrist_1_joint"/>
    <position class="size1" name="wrist_2" joint="wrist_2_joint"/>
    <position class="size1" name="wrist_3" joint="wrist_3_joint"/>
    <position name="finger_left_act" joint="finger_left_joint" kp="200" ctrlrange="0 0.04"/>
    <position name="finger_right_act" joint="finger_right_joint" kp="200" ctrlrange="0 0.04"/>
  </actuator>
</mujoco>
