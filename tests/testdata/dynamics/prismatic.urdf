<?xml version="1.0"?>
<!-- Gantry-style arm for the dynamics cross-checks: a vertical prismatic lift, a revolute
     shoulder, a horizontal prismatic slide along a tilted axis, a revolute wrist. Written by hand. -->
<robot name="dyn_prismatic">
  <link name="base"/>
  <joint name="lift" type="prismatic">
    <parent link="base"/>
    <child link="carriage"/>
    <origin xyz="0.1 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.5" upper="0.5" effort="500" velocity="1"/>
    <dynamics damping="2"/>
  </joint>
  <link name="carriage">
    <inertial>
      <origin xyz="0.02 0.01 0.05" rpy="0 0.1 0"/>
      <mass value="5"/>
      <inertia ixx="0.05" iyy="0.04" izz="0.06" ixy="0.001" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="carriage"/>
    <child link="boom"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="2"/>
    <dynamics damping="0.2"/>
  </joint>
  <link name="boom">
    <inertial>
      <origin xyz="0.25 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.004" iyy="0.04" izz="0.042" ixy="0" ixz="0.001" iyz="0"/>
    </inertial>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="boom"/>
    <child link="slider"/>
    <origin xyz="0.3 0 0" rpy="0.2 0 0"/>
    <axis xyz="1 0 0.3"/>
    <limit lower="-0.2" upper="0.3" effort="200" velocity="1"/>
    <dynamics damping="1"/>
  </joint>
  <link name="slider">
    <inertial>
      <origin xyz="0.05 0 -0.02" rpy="0.1 0.1 0.1"/>
      <mass value="1.2"/>
      <inertia ixx="0.002" iyy="0.003" izz="0.0035" ixy="0" ixz="0" iyz="0.0001"/>
    </inertial>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="slider"/>
    <child link="hand"/>
    <origin xyz="0.1 0 -0.05" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="20" velocity="3"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0 0 0.04"/>
      <mass value="0.5"/>
      <inertia ixx="0.0006" iyy="0.0006" izz="0.0003" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
