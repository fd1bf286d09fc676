<mujoco model="conveyance">
  <!-- Conveyance challenge of the Tendency RL paper (App. C.4), built from primitives: a gantry crane with a
       three-finger gripper (three radial slide fingers), a ball, and four baskets of which one is green per
       episode. Everything is named; shadows and multisampling are off for fast headless rendering. -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="64" offheight="64"/>
  </visual>
  <asset>
    <material name="floor" rgba="0.55 0.55 0.55 1"/>
    <material name="basket" rgba="0.75 0.2 0.2 1"/>
    <material name="crane" rgba="0.3 0.3 0.35 1"/>
    <material name="finger" rgba="0.9 0.8 0.2 1"/>
    <material name="ball" rgba="0.2 0.4 0.9 1"/>
  </asset>
  <worldbody>
    <light name="top_light" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="1.5 1.5 1.5" material="floor"/>  <!-- coarse render grid: cheap -->
    <body name="carriage" pos="0 0 0.6">
      <joint name="crane_x" type="slide" axis="1 0 0" range="-0.7 0.7" damping="50"/>
      <joint name="crane_y" type="slide" axis="0 1 0" range="-0.7 0.7" damping="50"/>
      <joint name="crane_z" type="slide" axis="0 0 1" range="-0.55 0.3" damping="50"/>
      <geom name="carriage_geom" type="box" size="0.09 0.09 0.02" material="crane" mass="2"/>
      <!-- looks straight down (a MuJoCo camera looks along its -z axis) -->
      <camera name="gripper_cam" pos="0 0 -0.03" fovy="90"/>
        <body name="finger_0" pos="0.0750 0.0000 -0.06">
          <joint name="finger_0_joint" type="slide" axis="-1.0000 -0.0000 0" range="0 0.06" damping="2"/>
          <geom name="finger_0_geom" type="box" size="0.012 0.012 0.045" material="finger" friction="2 0.01 0.001"/>
        </body>
        <body name="finger_1" pos="-0.0375 0.0650 -0.06">
          <joint name="finger_1_joint" type="slide" axis="0.5000 -0.8660 0" range="0 0.06" damping="2"/>
          <geom name="finger_1_geom" type="box" size="0.012 0.012 0.045" material="finger" friction="2 0.01 0.001"/>
        </body>
        <body name="finger_2" pos="-0.0375 -0.0650 -0.06">
          <joint name="finger_2_joint" type="slide" axis="0.5000 0.8660 0" range="0 0.06" damping="2"/>
          <geom name="finger_2_geom" type="box" size="0.012 0.012 0.045" material="finger" friction="2 0.01 0.001"/>
        </body>
    </body>
    <body name="ball" pos="0 0 0.04">
      <freejoint name="ball_free"/>
      <geom name="ball_geom" type="sphere" size="0.04" mass="0.05" material="ball" friction="2 0.01 0.001"/>
    </body>
    <body name="basket_0" pos="0.3182 0.3182 0">
      <geom name="basket_0_floor" type="box" size="0.09 0.09 0.01" pos="0 0 0.01" material="basket"/>
      <geom name="basket_0_wall_n" type="box" size="0.09 0.01 0.05" pos="0 0.09 0.05" material="basket"/>
      <geom name="basket_0_wall_s" type="box" size="0.09 0.01 0.05" pos="0 -0.09 0.05" material="basket"/>
      <geom name="basket_0_wall_e" type="box" size="0.01 0.09 0.05" pos="0.09 0 0.05" material="basket"/>
      <geom name="basket_0_wall_w" type="box" size="0.01 0.09 0.05" pos="-0.09 0 0.05" material="basket"/>
    </body>
    <body name="basket_1" pos="-0.3182 0.3182 0">
      <geom name="basket_1_floor" type="box" size="0.09 0.09 0.01" pos="0 0 0.01" material="basket"/>
      <geom name="basket_1_wall_n" type="box" size="0.09 0.01 0.05" pos="0 0.09 0.05" material="basket"/>
      <geom name="basket_1_wall_s" type="box" size="0.09 0.01 0.05" pos="0 -0.09 0.05" material="basket"/>
      <geom name="basket_1_wall_e" type="box" size="0.01 0.09 0.05" pos="0.09 0 0.05" material="basket"/>
      <geom name="basket_1_wall_w" type="box" size="0.01 0.09 0.05" pos="-0.09 0 0.05" material="basket"/>
    </body>
    <body name="basket_2" pos="-0.3182 -0.3182 0">
      <geom name="basket_2_floor" type="box" size="0.09 0.09 0.01" pos="0 0 0.01" material="basket"/>
      <geom name="basket_2_wall_n" type="box" size="0.09 0.01 0.05" pos="0 0.09 0.05" material="basket"/>
      <geom name="basket_2_wall_s" type="box" size="0.09 0.01 0.05" pos="0 -0.09 0.05" material="basket"/>
      <geom name="basket_2_wall_e" type="box" size="0.01 0.09 0.05" pos="0.09 0 0.05" material="basket"/>
      <geom name="basket_2_wall_w" type="box" size="0.01 0.09 0.05" pos="-0.09 0 0.05" material="basket"/>
    </body>
    <body name="basket_3" pos="0.3182 -0.3182 0">
      <geom name="basket_3_floor" type="box" size="0.09 0.09 0.01" pos="0 0 0.01" material="basket"/>
      <geom name="basket_3_wall_n" type="box" size="0.09 0.01 0.05" pos="0 0.09 0.05" material="basket"/>
      <geom name="basket_3_wall_s" type="box" size="0.09 0.01 0.05" pos="0 -0.09 0.05" material="basket"/>
      <geom name="basket_3_wall_e" type="box" size="0.01 0.09 0.05" pos="0.09 0 0.05" material="basket"/>
      <geom name="basket_3_wall_w" type="box" size="0.01 0.09 0.05" pos="-0.09 0 0.05" material="basket"/>
    </body>
  </worldbody>
  <actuator>
    <position name="crane_x_act" joint="crane_x" kp="2000" ctrlrange="-0.7 0.7"/>
    <position name="crane_y_act" joint="crane_y" kp="2000" ctrlrange="-0.7 0.7"/>
    <position name="crane_z_act" joint="crane_z" kp="2000" ctrlrange="-0.55 0.3"/>
    <position name="finger_0_act" joint="finger_0_joint" kp="100" ctrlrange="0 0.06"/>
    <position name="finger_1_act" joint="finger_1_joint" kp="100" ctrlrange="0 0.06"/>
    <position name="finger_2_act" joint="finger_2_joint" kp="100" ctrlrange="0 0.06"/>
  </actuator>
</mujoco>
