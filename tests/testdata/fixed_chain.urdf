<?xml version="1.0"?>
<!-- Fixed chains written for armenv's converter tests (inertia tensors diagonal in their rotated
     frames, so MuJoCo's importer needs no eigensolver and can be compared to 1e-9): the world link, a base welded to it,
     a moving link carrying a chain of fixed links (one massless, one with mass), a second
     moving link whose mass sits only on a link fixed to it, and a bare tool frame. -->
<robot name="fixed_chain">
  <link name="world"/>
  <joint name="world_to_base" type="fixed">
    <parent link="world"/>
    <child link="base"/>
    <origin xyz="0 0 0.5" rpy="0 0 0.3"/>
  </joint>
  <link name="base">
    <inertial>
      <mass value="5"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <collision><geometry><cylinder radius="0.1" length="0.1"/></geometry></collision>
  </link>

  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="2"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0.2 0"/>
      <mass value="2"/>
      <inertia ixx="0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <collision><origin xyz="0.1 0 0"/><geometry><box size="0.2 0.05 0.05"/></geometry></collision>
  </link>
  <joint name="l1_to_bracket" type="fixed">
    <parent link="l1"/>
    <child link="bracket"/>
    <origin xyz="0.2 0 0" rpy="0.5 0 0"/>
  </joint>
  <link name="bracket"/>
  <joint name="bracket_to_motor" type="fixed">
    <parent link="bracket"/>
    <child link="motor"/>
    <origin xyz="0.02 0 0.03" rpy="0 0 1.2"/>
  </joint>
  <link name="motor">
    <inertial>
      <origin xyz="0 0.01 0" rpy="0.1 0.2 0.3"/>
      <mass value="0.8"/>
      <inertia ixx="0.002" iyy="0.0015" izz="0.001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><geometry><cylinder radius="0.03" length="0.06"/></geometry></visual>
  </link>

  <joint name="j2" type="revolute">
    <parent link="motor"/>
    <child link="l2"/>
    <origin xyz="0 0 0.05" rpy="-0.5 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="20" velocity="3"/>
  </joint>
  <link name="l2"/>
  <joint name="l2_to_l2_mass" type="fixed">
    <parent link="l2"/>
    <child link="l2_mass"/>
    <origin xyz="0.15 0 0"/>
  </joint>
  <link name="l2_mass">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.001" iyy="0.004" izz="0.004" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <collision><geometry><box size="0.3 0.04 0.04"/></geometry></collision>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="l2_mass"/>
    <child link="tool"/>
    <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="tool"/>
</robot>
