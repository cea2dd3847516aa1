<?xml version="1.0"?>
<!-- Branching kinematic tree for the dynamics cross-checks: a waist joint carrying two arms
     (one with a continuous wrist), a fused fixed link inside a branch. Written by hand. -->
<robot name="dyn_tree">
  <link name="base"/>
  <joint name="waist" type="revolute">
    <parent link="base"/>
    <child link="torso"/>
    <origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
    <dynamics damping="0.4"/>
  </joint>
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0.2"/>
      <mass value="6"/>
      <inertia ixx="0.1" iyy="0.12" izz="0.05" ixy="0.003" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="left_shoulder" type="revolute">
    <parent link="torso"/>
    <child link="left_upper"/>
    <origin xyz="0 0.2 0.4" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/>
  </joint>
  <link name="left_upper">
    <inertial>
      <origin xyz="0.1 0 0.05" rpy="0.2 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.003" iyy="0.01" izz="0.011" ixy="0" ixz="0.0005" iyz="0"/>
    </inertial>
  </link>
  <joint name="left_elbow" type="revolute">
    <parent link="left_upper"/>
    <child link="left_fore"/>
    <origin xyz="0.25 0 0" rpy="0 0 0.4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="left_fore">
    <inertial>
      <origin xyz="0.12 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.001" iyy="0.006" izz="0.0062" ixy="0.0001" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="left_hand_joint" type="fixed">
    <parent link="left_fore"/>
    <child link="left_hand"/>
    <origin xyz="0.25 0 0" rpy="0.3 0 0"/>
  </joint>
  <link name="left_hand">
    <inertial>
      <origin xyz="0.03 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" iyy="0.0003" izz="0.0003" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="right_shoulder" type="revolute">
    <parent link="torso"/>
    <child link="right_upper"/>
    <origin xyz="0 -0.2 0.4" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/>
  </joint>
  <link name="right_upper">
    <inertial>
      <origin xyz="0.1 0 -0.05"/>
      <mass value="1.4"/>
      <inertia ixx="0.003" iyy="0.009" izz="0.010" ixy="0" ixz="0" iyz="0.0004"/>
    </inertial>
  </link>
  <joint name="right_elbow" type="revolute">
    <parent link="right_upper"/>
    <child link="right_fore"/>
    <origin xyz="0.25 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="50" velocity="2"/>
  </joint>
  <link name="right_fore">
    <inertial>
      <origin xyz="0.1 0.01 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.001" iyy="0.005" izz="0.0052" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="right_wrist" type="continuous">
    <parent link="right_fore"/>
    <child link="right_hand"/>
    <origin xyz="0.22 0 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.02"/>
  </joint>
  <link name="right_hand">
    <inertial>
      <origin xyz="0 0.02 0.03"/>
      <mass value="0.35"/>
      <inertia ixx="0.0003" iyy="0.0002" izz="0.00025" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="head_pan" type="continuous">
    <parent link="torso"/>
    <child link="head"/>
    <origin xyz="0 0 0.55"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="0.03 0 0.08"/>
      <mass value="0.8"/>
      <inertia ixx="0.002" iyy="0.002" izz="0.0015" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
