<?xml version="1.0"?>
<!-- bad: non-standard capsule geometry -->
<robot name="x">
  <link name="a">
    <collision><geometry><capsule radius="0.1" length="0.5"/></geometry></collision>
  </link>
</robot>
