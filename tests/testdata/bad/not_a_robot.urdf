<?xml version="1.0"?>
<!-- bad: the root element is not <robot> -->
<model name="x">
  <link name="a"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
</model>
