<?xml version="1.0"?>
<!-- bad: a joint whose child link is missing -->
<robot name="x">
  <link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j" type="continuous"><parent link="a"/><child link="ghost"/></joint>
</robot>
