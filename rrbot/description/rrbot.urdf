<?xml version="1.0"?>
<!--
  RRBot: a two-link revolute arm, effort-controlled, after the RRBot of ros2_control_demos.

  Physical parameters (as published for the demo robot):
    links        1 kg each, boxes 0.1 x 0.1 x 1 m, centre of mass 0.45 m from the joint
                 (box centre 0.5 m along the link minus the 0.05 m axle offset),
                 ixx = iyy = m (w^2 + h^2) / 12 = 0.084167, izz = m (2 w^2) / 12 = 0.0016667 kg m^2
    joint2       0.9 m above joint1 (link length 1 m minus two 0.05 m axle offsets)
    base         1 kg, 0.1 x 0.1 x 2 m box fixed to the world; joint1 at 1.95 m
    axes         both (0 1 0); viscous damping 0.7 N m s/rad on both joints
  q = 0 is upright: the links point along +z, so the arm is an inverted double pendulum.

  Limits match the default controller configuration: effort +/-3 N m (the original's),
  velocity 5 rad/s, position +/-3.14159 rad (the controller's hard bounds are +/-3.10 rad).
-->
<robot name="rrbot">
  <material name="black"><color rgba="0.0 0.0 0.0 1.0"/></material>
  <material name="orange"><color rgba="1.0 0.4235 0.0392 1.0"/></material>

  <link name="world"/>

  <joint name="fixed" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
  </joint>

  <link name="base_link">
    <collision>
      <origin xyz="0 0 1" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 2"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 1" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 2"/></geometry>
      <material name="orange"/>
    </visual>
    <inertial>
      <origin xyz="0 0 1" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.33416667" ixy="0" ixz="0" iyy="0.33416667" iyz="0" izz="0.0016667"/>
    </inertial>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0.1 1.95" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="3" velocity="5"/>
    <dynamics damping="0.7" friction="0"/>
  </joint>

  <link name="link1">
    <collision>
      <origin xyz="0 0 0.45" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 1"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.45" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 1"/></geometry>
      <material name="black"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.45" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.084167" ixy="0" ixz="0" iyy="0.084167" iyz="0" izz="0.0016667"/>
    </inertial>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.1 0.9" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="3" velocity="5"/>
    <dynamics damping="0.7" friction="0"/>
  </joint>

  <link name="link2">
    <collision>
      <origin xyz="0 0 0.45" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 1"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.45" rpy="0 0 0"/>
      <geometry><box size="0.1 0.1 1"/></geometry>
      <material name="orange"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0.45" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.084167" ixy="0" ixz="0" iyy="0.084167" iyz="0" izz="0.0016667"/>
    </inertial>
  </link>

  <!-- The tool frame at the tip of link2 (massless, folded into link2). -->
  <joint name="tool_joint" type="fixed">
    <origin xyz="0 0 1" rpy="0 0 0"/>
    <parent link="link2"/>
    <child link="tool_link"/>
  </joint>
  <link name="tool_link"/>

  <ros2_control name="RRBotSystemEffort" type="system">
    <hardware>
      <plugin>rrbot/SimulatedRRBot</plugin>
    </hardware>
    <joint name="joint1">
      <command_interface name="effort">
        <param name="min">-3</param>
        <param name="max">3</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.0</param>
      </state_interface>
      <state_interface name="velocity"/>
    </joint>
    <joint name="joint2">
      <command_interface name="effort">
        <param name="min">-3</param>
        <param name="max">3</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.0</param>
      </state_interface>
      <state_interface name="velocity"/>
    </joint>
  </ros2_control>
</robot>
