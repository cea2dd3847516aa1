<?xml version="1.0"?>
<!-- bad: unexpanded xacro -->
<robot name="x" xmlns:xacro="http://ros.org/wiki/xacro">
  <link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 ${height}"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
