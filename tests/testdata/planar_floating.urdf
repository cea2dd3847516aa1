<?xml version="1.0"?>
<!-- Planar and floating joints (armenv converter tests): a puck that slides and turns on a
     table (planar, normal z) and a free-floating ball. -->
<robot name="planar_floating">
  <link name="world"/>
  <joint name="table_joint" type="fixed"><parent link="world"/><child link="table"/></joint>
  <link name="table">
    <collision><origin xyz="0 0 -0.05"/><geometry><box size="2 2 0.1"/></geometry></collision>
  </link>
  <joint name="puck_plane" type="planar">
    <parent link="table"/>
    <child link="puck"/>
    <origin xyz="0 0 0.03"/>
    <axis xyz="0 0 1"/>
    <limit effort="5" velocity="1"/>
  </joint>
  <link name="puck">
    <inertial><mass value="0.2"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0002" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><cylinder radius="0.05" length="0.02"/></geometry></collision>
  </link>
  <joint name="ball_free" type="floating">
    <parent link="world"/>
    <child link="ball"/>
    <origin xyz="0.5 0 1"/>
  </joint>
  <link name="ball">
    <inertial><mass value="0.1"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
</robot>
