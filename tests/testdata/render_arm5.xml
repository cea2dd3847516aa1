<!-- a small 5-joint arm for the rendering tests (a stand-in of the paper arm's layout:
     a base cylinder, three long links, a cube at the end) -->
<mujoco model="render_arm5">
  <compiler autolimits="true" angle="radian"/>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="joint1" type="hinge" axis="0 0 1" range="-3.14 3.14"/>
      <geom type="cylinder" size="0.1 0.15" pos="0 0 0.15" rgba="0.8 0.3 0.2 1"/>
      <body name="link2" pos="0 0 0.3">
        <joint name="joint2" type="hinge" axis="0 1 0" range="-1.57 1.57"/>
        <geom type="cylinder" size="0.05 0.25" pos="0 0 0.25" rgba="0.2 0.5 0.8 1"/>
        <body name="link3" pos="0 0 0.5">
          <joint name="joint3" type="hinge" axis="0 1 0" range="-2.5 2.5"/>
          <geom type="cylinder" size="0.05 0.25" pos="0 0 0.25" rgba="0.2 0.7 0.3 1"/>
          <body name="link4" pos="0 0 0.5">
            <joint name="joint4" type="hinge" axis="0 1 0" range="-2.5 2.5"/>
            <geom type="cylinder" size="0.05 0.25" pos="0 0 0.25" rgba="0.8 0.7 0.2 1"/>
            <body name="link5" pos="0 0 0.5">
              <joint name="joint5" type="hinge" axis="0 0 1" range="-3.14 3.14"/>
              <geom type="box" size="0.06 0.06 0.06" pos="0 0 0.06" rgba="0.6 0.3 0.7 1"/>
              <site name="tool" pos="0 0 0.12"/>
            </body>
          </body>
        </body>
      </body>
    </body>
    <camera name="side" pos="3 0 1" xyaxes="0 1 0 -0.3 0 1"/>
  </worldbody>
</mujoco>
