# The paper arm's controllers (paper_arm5_controllers.yaml: the paper's Table 6) and the gripper's:
# ROS 1's gripper_action_controller with the effort interface, a position PID on the driven
# finger (the other follows by its mimic) whose effort is clamped to max_effort, the spec's grip
# force limit. Finger gains: per finger 0.75 kg, both moved together (1.5 kg); p = 2000 N/m
# saturates at 200 N beyond 0.1 m of error; d = 100 N·s/m gives a damping ratio of
# 100 / (2·sqrt(2000·1.5)) = 0.91; no integral (PD, as the arm's).
# Publish all joint states -----
joint_state_controller:
  type: joint_state_controller/JointStateController
  publish_rate: 50

# Position Controllers -----
joint1_position_controller:
  type: effort_controllers/JointPositionController
  joint: base_link_link_01
  pid: {p: 2000.0, i: 100, d: 500.0}
joint2_position_controller:
  type: effort_controllers/JointPositionController
  joint: link_01_link_02
  pid: {p: 50000.0, i: 100, d: 2000.0}
joint3_position_controller:
  type: effort_controllers/JointPositionController
  joint: link_02_link_03
  pid: {p: 20000.0, i: 50, d: 1000.0}
joint4_position_controller:
  type: effort_controllers/JointPositionController
  joint: link_03_link_04
  pid: {p: 2000.0, i: 50, d: 200.0}
joint5_position_controller:
  type: effort_controllers/JointPositionController
  joint: link_04_link_05
  pid: {p: 700.0, i: 50, d: 70.0}

# Gripper -----
gripper_controller:
  type: effort_controllers/GripperActionController
  joint: gripper_left_finger_joint
  gains:
    gripper_left_finger_joint: {p: 2000.0, i: 0, d: 100.0}
  max_effort: 200
  goal_tolerance: 0.002
  stall_velocity_threshold: 0.001
  stall_timeout: 1.0
