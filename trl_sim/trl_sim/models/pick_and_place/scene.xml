<mujoco model="pick_and_place">
  <!-- Recurrent pick-and-place of the Tendency RL paper (App. C.5), from primitives: a mobile agent (planar
       x, y and yaw) with an electromagnet in front of its camera, and three plates to pile into one stack.
       The magnet is a weld constraint per plate, switched on at run time. Everything is named; shadows and
       multisampling are off. -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <global offwidth="160" offheight="32"/>
  </visual>
  <asset>
    <material name="floor" rgba="0.55 0.55 0.55 1"/>
    <material name="agent" rgba="0.3 0.3 0.35 1"/>
    <material name="magnet" rgba="0.8 0.1 0.1 1"/>
    <material name="plate_0" rgba="0.9 0.8 0.2 1"/>
    <material name="plate_1" rgba="0.2 0.6 0.9 1"/>
    <material name="plate_2" rgba="0.3 0.8 0.3 1"/>
  </asset>
  <worldbody>
    <light name="top_light" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="2 2 2" material="floor"/>
    <body name="agent" pos="0 0 0.1">  <!-- at the origin: agent_x, agent_y are world coordinates -->
      <joint name="agent_x" type="slide" axis="1 0 0" range="-1.5 1.5" damping="40"/>
      <joint name="agent_y" type="slide" axis="0 1 0" range="-1.5 1.5" damping="40"/>
      <joint name="agent_yaw" type="hinge" axis="0 0 1" range="-50 50" damping="10"/>  <!-- 8 turns each way -->
      <!-- the agent does not collide with the plates: it reaches over them with its magnet -->
      <geom name="agent_geom" type="cylinder" size="0.08 0.1" material="agent" contype="0" conaffinity="0"
          mass="5"/>
      <geom name="magnet_geom" type="box" size="0.03 0.03 0.01" pos="0.15 0 0.05" material="magnet" contype="0"
          conaffinity="0" mass="0.1"/>
      <site name="magnet" pos="0.15 0 0.0"/>
      <!-- first-person view along the agent's heading (+x): 160 x 32, about 117 degrees wide -->
      <camera name="panorama" pos="0.05 0 0.12" xyaxes="0 -1 0 0.2 0 1" fovy="36"/>
    </body>
    <body name="plate_0" pos="0.0 0.0 0.01">
      <freejoint name="plate_0_free"/>
      <geom name="plate_0_geom" type="cylinder" size="0.05 0.01" material="plate_0" mass="0.1"
          friction="1 0.01 0.001"/>
    </body>
    <body name="plate_1" pos="0.6 0.4 0.01">
      <freejoint name="plate_1_free"/>
      <geom name="plate_1_geom" type="cylinder" size="0.05 0.01" material="plate_1" mass="0.1"
          friction="1 0.01 0.001"/>
    </body>
    <body name="plate_2" pos="-0.5 0.5 0.01">
      <freejoint name="plate_2_free"/>
      <geom name="plate_2_geom" type="cylinder" size="0.05 0.01" material="plate_2" mass="0.1"
          friction="1 0.01 0.001"/>
    </body>
  </worldbody>
  <equality>
    <weld name="magnet_plate_0" body1="agent" body2="plate_0" active="false"/>
    <weld name="magnet_plate_1" body1="agent" body2="plate_1" active="false"/>
    <weld name="magnet_plate_2" body1="agent" body2="plate_2" active="false"/>
  </equality>
  <actuator>
    <position name="agent_x_act" joint="agent_x" kp="800" ctrlrange="-1.5 1.5"/>
    <position name="agent_y_act" joint="agent_y" kp="800" ctrlrange="-1.5 1.5"/>
    <position name="agent_yaw_act" joint="agent_yaw" kp="200" ctrlrange="-50 50"/>
  </actuator>
</mujoco>
