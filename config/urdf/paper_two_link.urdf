<?xml version="1.0"?>
<!--
  The paper's planar two-link arm (THEORY [P1]-[P2], Slotine & Li's arm with the end effector
  lumped into link 2), with the default ArmParams: the same arm as afc_ros/core/arm.py, for the
  URDF path of the plant (test/test_urdf.py checks the two at every tick of a whole run).

  Both joints turn about z, so the arm moves in the x-y plane and gravity along -z exerts no
  torque on it: the paper's arm has none.  Link 2's centre of mass sits at lce from joint 2 at
  the angle -de from the link's axis: [P2]'s a3 = me l1 lce cos(de) and a4 = me l1 lce sin(de)
  enter M12 as a3 cos(q2) + a4 sin(q2), which is the cross term of a mass at -de
  (doc/decisions/0051-paper-arm-as-urdf.md).  Inertias are about each centre of mass;
  only izz acts in the plane.  The limits are wide: the paper's arm has none.  Each link is
  drawn as a box (its visual), which a viewer shows and the dynamics ignore.  This is
  TwoLinkArm().to_urdf(), what plant_node publishes on robot_description (test_urdf_plant).
-->
<robot name="paper_two_link">
  <link name="base_link"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.8 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0.11"/>
    </inertial>
    <visual>
      <origin xyz="0.6 0 0" rpy="0 0 0"/>
      <geometry><box size="1.2 0.06 0.06"/></geometry>
    </visual>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.649519052838329 -0.37499999999999994 0"/>
      <mass value="3.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0.23"/>
    </inertial>
    <visual>
      <origin xyz="0.649519052838329 -0.37499999999999994 0" rpy="0 0 -0.5235987755982988"/>
      <geometry><box size="1.5 0.06 0.06"/></geometry>
    </visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" effort="1000000" velocity="1000"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.2 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" effort="1000000" velocity="1000"/>
  </joint>
</robot>
