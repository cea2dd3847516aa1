<?xml version="1.0"?>
<!-- bad: ASCII STL mesh -->
<robot name="x">
  <link name="a">
    <collision><geometry><mesh filename="ascii.stl"/></geometry></collision>
  </link>
</robot>
