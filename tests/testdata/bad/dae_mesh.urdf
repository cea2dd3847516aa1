<?xml version="1.0"?>
<!-- bad: Collada mesh -->
<robot name="x">
  <link name="a">
    <visual><geometry><mesh filename="meshes/body.dae"/></geometry></visual>
  </link>
</robot>
