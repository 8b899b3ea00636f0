<?xml version="1.0"?>
<!-- A small test arm for the golden-file test of udq-codegen: a revolute shoulder, a
     fixed bracket, a prismatic slide and a tool frame. Written for this test (CC0). -->
<robot name="two_link">
  <link name="base"/>
  <link name="upper">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <link name="bracket">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <link name="slider">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.004" ixy="0.0001" ixz="0" iyy="0.004" iyz="0" izz="0.0008"/>
    </inertial>
  </link>
  <link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" velocity="2.0" effort="40"/>
  </joint>
  <joint name="bracket_mount" type="fixed">
    <parent link="upper"/>
    <child link="bracket"/>
    <origin xyz="0 0 0.4" rpy="1.5707963267948966 0 0"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="bracket"/>
    <child link="slider"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.3" velocity="0.5" effort="100"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="slider"/>
    <child link="tool"/>
    <origin xyz="0 0 0.25" rpy="0 0.2 0"/>
  </joint>
</robot>
