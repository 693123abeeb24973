<?xml version="1.0"?>
<!--
  A planar three-link arm (config/scenarios/planar3.yaml): three revolute joints about z, so the
  arm moves in the x-y plane and gravity along -z exerts no torque on it, as on the paper's arm.
  Link i is a uniform rod of length l_i and mass m_i: centre of mass at l_i / 2, izz = m_i l_i^2 / 12
  (+ 0.01 kg m^2 for the joint's motor).  Lengths 1.0, 0.8, 0.6 m; masses 2.0, 1.5, 1.0 kg.
  Limits: +-pi (the arm folds onto itself beyond), 200 N m, 10 rad/s (the plant stops the arm past
  them; afc's start from zero knowledge reaches 7 rad/s on joint 3).  Each link is drawn as a box
  (its visual; no mesh), so that Foxglove's 3D panel shows the arm from the URDF alone.
-->
<robot name="planar3">
  <link name="base_link"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.176667"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0"/>
      <geometry><box size="1.0 0.05 0.05"/></geometry>
    </visual>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.4 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.09"/>
    </inertial>
    <visual>
      <origin xyz="0.4 0 0"/>
      <geometry><box size="0.8 0.05 0.05"/></geometry>
    </visual>
  </link>
  <link name="link3">
    <inertial>
      <origin xyz="0.3 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.04"/>
    </inertial>
    <visual>
      <origin xyz="0.3 0 0"/>
      <geometry><box size="0.6 0.05 0.05"/></geometry>
    </visual>
  </link>
  <link name="tool"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="200" velocity="10"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="200" velocity="10"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.8 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="200" velocity="10"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="0.6 0 0"/>
  </joint>
</robot>
