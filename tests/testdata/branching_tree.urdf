<?xml version="1.0"?>
<!-- A branching tree written for armenv's converter tests: a torso with two arms and a head.
     Revolute, continuous and prismatic joints; rotated inertial frames with products of
     inertia; box, cylinder and sphere geometry; named and inline materials; dynamics. -->
<robot name="branching_tree">
  <material name="grey"><color rgba="0.5 0.5 0.5 1"/></material>
  <material name="orange"><color rgba="1 0.5 0 1"/></material>

  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.4" iyy="0.35" izz="0.2" ixy="0.01" ixz="0" iyz="0.02"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.2"/>
      <geometry><box size="0.3 0.4 0.5"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.2"/>
      <geometry><box size="0.3 0.4 0.5"/></geometry>
    </collision>
  </link>

  <joint name="left_shoulder" type="revolute">
    <parent link="torso"/>
    <child link="left_upper"/>
    <origin xyz="0 0.25 0.4" rpy="0.3 -0.2 0.1"/>
    <axis xyz="0 1 1"/>
    <limit lower="-1.5" upper="2.0" effort="40" velocity="3"/>
    <dynamics damping="0.5" friction="0.1"/>
  </joint>
  <link name="left_upper">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0.4 0.1 -0.3"/>
      <mass value="2.5"/>
      <inertia ixx="0.03" iyy="0.025" izz="0.006" ixy="0.001" ixz="-0.002" iyz="0.0005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15"/>
      <geometry><cylinder radius="0.05" length="0.3"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.15"/>
      <geometry><cylinder radius="0.05" length="0.3"/></geometry>
    </collision>
  </link>

  <joint name="left_elbow" type="continuous">
    <parent link="left_upper"/>
    <child link="left_lower"/>
    <origin xyz="0 0 -0.3" rpy="0 0.5 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="20" velocity="5"/>
    <dynamics damping="0.2"/>
  </joint>
  <link name="left_lower">
    <inertial>
      <origin xyz="0.01 0 -0.12" rpy="0 0 0.7"/>
      <mass value="1.2"/>
      <inertia ixx="0.012" iyy="0.011" izz="0.002" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.12"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="inline_blue"><color rgba="0.1 0.2 0.9 1"/></material>
    </visual>
  </link>

  <joint name="right_shoulder" type="revolute">
    <parent link="torso"/>
    <child link="right_upper"/>
    <origin xyz="0 -0.25 0.4" rpy="-0.3 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="1.0" effort="40" velocity="3"/>
  </joint>
  <link name="right_upper">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.03" iyy="0.03" izz="0.005" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.15" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.3"/></geometry>
    </collision>
  </link>

  <joint name="right_slide" type="prismatic">
    <parent link="right_upper"/>
    <child link="right_lower"/>
    <origin xyz="0 0 -0.3"/>
    <axis xyz="0 0 -3"/>
    <limit lower="0" upper="0.2" effort="100" velocity="0.5"/>
    <dynamics damping="3" friction="1"/>
  </joint>
  <link name="right_lower">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0.2 0.3 0.4"/>
      <mass value="1"/>
      <inertia ixx="0.01" iyy="0.009" izz="0.003" ixy="0.0002" ixz="0.0001" iyz="-0.0003"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.1"/>
      <geometry><box size="0.05 0.05 0.2"/></geometry>
    </collision>
  </link>

  <joint name="neck" type="continuous">
    <parent link="torso"/>
    <child link="head"/>
    <origin xyz="0 0 0.5"/>
    <axis xyz="0 0 1"/>
    <limit effort="5" velocity="2"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="1.5"/>
      <inertia ixx="0.006" iyy="0.006" izz="0.006" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1"/>
      <geometry><sphere radius="0.1"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1"/>
      <geometry><sphere radius="0.1"/></geometry>
    </collision>
  </link>
</robot>
