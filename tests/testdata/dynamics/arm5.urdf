<?xml version="1.0"?>
<!-- 5-joint serial arm for the dynamics cross-checks: rotated joint frames, off-diagonal and
     rotated inertias, a fused fixed tool link, joint damping. Written by hand for armenv tests. -->
<robot name="dyn_arm5">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="4"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.01 -0.02 0.15" rpy="0.1 0.2 0.3"/>
      <mass value="3.2"/>
      <inertia ixx="0.05" iyy="0.06" izz="0.03" ixy="0.004" ixz="-0.002" iyz="0.001"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0 0.05 0.3" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="100" velocity="2"/>
    <dynamics damping="0.3"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="0.2 0.01 -0.02" rpy="0 0.4 -0.2"/>
      <mass value="2.5"/>
      <inertia ixx="0.01" iyy="0.04" izz="0.045" ixy="-0.001" ixz="0.002" iyz="0.0005"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0.4 0 0" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="80" velocity="2"/>
    <dynamics damping="0.2"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="0.15 0 0.01" rpy="0.3 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.006" iyy="0.02" izz="0.022" ixy="0" ixz="0.001" iyz="0"/>
    </inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="l3"/>
    <child link="l4"/>
    <origin xyz="0.3 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0.2 0.1 0.97"/>
    <limit lower="-2.5" upper="2.5" effort="50" velocity="3"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="l4">
    <inertial>
      <origin xyz="0 0.01 0.08" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.004" iyy="0.004" izz="0.002" ixy="0.0002" ixz="0" iyz="-0.0001"/>
    </inertial>
  </link>
  <joint name="j5" type="continuous">
    <parent link="l4"/>
    <child link="l5"/>
    <origin xyz="0 0 0.16" rpy="0 0.2 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.05"/>
  </joint>
  <link name="l5">
    <inertial>
      <origin xyz="0.02 0 0.03"/>
      <mass value="0.6"/>
      <inertia ixx="0.001" iyy="0.0012" izz="0.0008" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="l5"/>
    <child link="tool"/>
    <origin xyz="0.05 0 0.1" rpy="0 0.5 0"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.02"/>
      <mass value="0.4"/>
      <inertia ixx="0.0005" iyy="0.0005" izz="0.0003" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
