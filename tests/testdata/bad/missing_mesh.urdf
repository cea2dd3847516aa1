<?xml version="1.0"?>
<!-- bad: mesh file that does not exist -->
<robot name="x">
  <link name="a">
    <visual><geometry><mesh filename="package://nowhere_pkg/meshes/missing.stl"/></geometry></visual>
  </link>
</robot>
