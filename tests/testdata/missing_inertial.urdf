<?xml version="1.0"?>
<!-- A moving link without <inertial> (armenv converter tests): an error by default; with
     --inertia-from-geometry its mass comes from its collision box, cylinder and sphere. -->
<robot name="missing_inertial">
  <link name="base">
    <inertial>
      <mass value="3"/>
      <inertia ixx="0.05" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="swing" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="0 0 0.2" rpy="0.1 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <link name="arm">
    <collision>
      <origin xyz="0.2 0 0" rpy="0 0.3 0"/>
      <geometry><box size="0.4 0.05 0.03"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.4 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.03" length="0.1"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.45 0.02 0.01"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
</robot>
