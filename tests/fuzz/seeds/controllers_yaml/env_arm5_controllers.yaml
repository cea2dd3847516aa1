# ros_control gains for tests/testdata/env_arm5.xml (differ from its MJCF numerics on purpose)
joint_state_controller:
  type: joint_state_controller/JointStateController
  publish_rate: 50
joint1_position_controller:
  type: effort_controllers/JointPositionController
  joint: joint1
  pid: {p: 250, i: 80, d: 15, i_clamp: 15, antiwindup: true}
joint2_position_controller:
  type: effort_controllers/JointPositionController
  joint: joint2
  pid: {p: 500, i: 300, d: 35, i_clamp: 50, antiwindup: true}
joint3_position_controller:
  type: effort_controllers/JointPositionController
  joint: joint3
  pid: {p: 350, i: 150, d: 18, i_clamp: 25, antiwindup: true}
joint4_position_controller:
  type: effort_controllers/JointPositionController
  joint: joint4
  pid: {p: 90, i: 40, d: 4, i_clamp: 8, antiwindup: true}
joint5_position_controller:
  type: effort_controllers/JointPositionController
  joint: joint5
  pid: {p: 15, d: 0.8}
