<!-- A small 5-joint arm for the env tests (hand-written; not the paper arm).
     joint1 yaws about z, joints 2-4 pitch about y, joint5 rolls about the last link's axis and
     is continuous (unlimited). Motors are named after their joints; the end effector is the
     `tool` site. Gains follow urdf2mjcf's convention: armenv_pid_JOINT = p i d i_min i_max aw. -->
<mujoco model="env_arm5">
  <compiler angle="radian"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <default>
    <joint damping="0.5" armature="0.01"/>
    <geom contype="0" conaffinity="0" type="capsule" size="0.04" density="1000"/>
  </default>
  <custom>
    <numeric name="armenv_pid_joint1" size="6" data="300 100 20 -20 20 0"/>
    <numeric name="armenv_pid_joint2" size="6" data="600 400 40 -60 60 0"/>
    <numeric name="armenv_pid_joint3" size="6" data="400 200 20 -30 30 0"/>
    <numeric name="armenv_pid_joint4" size="6" data="100 50 5 -10 10 1"/>
    <numeric name="armenv_pid_joint5" size="6" data="20 0 1 0 0 0"/>
    <numeric name="armenv_publish_rate" data="50"/>
  </custom>
  <worldbody>
    <geom name="base" type="box" size="0.1 0.1 0.05" pos="0 0 0.05"/>
    <body name="link1" pos="0 0 0.1">
      <joint name="joint1" type="hinge" axis="0 0 1" range="-3 3" limited="true"/>
      <geom fromto="0 0 0 0 0 0.2"/>
      <body name="link2" pos="0 0 0.2">
        <joint name="joint2" type="hinge" axis="0 1 0" range="-2 2" limited="true"/>
        <geom fromto="0 0 0 0 0 0.3"/>
        <body name="link3" pos="0 0 0.3">
          <joint name="joint3" type="hinge" axis="0 1 0" range="-2.5 2.5" limited="true"/>
          <geom fromto="0 0 0 0 0 0.3"/>
          <body name="link4" pos="0 0 0.3">
            <joint name="joint4" type="hinge" axis="0 1 0" range="-2.5 2.5" limited="true"/>
            <geom fromto="0 0 0 0 0 0.15"/>
            <body name="link5" pos="0 0 0.15">
              <joint name="joint5" type="hinge" axis="0 0 1" limited="false"/>
              <geom type="box" size="0.05 0.02 0.03" pos="0 0 0.03"/>
              <site name="tool" pos="0.0 0.0 0.08"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="joint1" joint="joint1" ctrlrange="-40 40" ctrllimited="true"/>
    <motor name="joint2" joint="joint2" ctrlrange="-80 80" ctrllimited="true"/>
    <motor name="joint3" joint="joint3" ctrlrange="-60 60" ctrllimited="true"/>
    <motor name="joint4" joint="joint4" ctrlrange="-20 20" ctrllimited="true"/>
    <motor name="joint5" joint="joint5" ctrlrange="-5 5" ctrllimited="true"/>
  </actuator>
</mujoco>
