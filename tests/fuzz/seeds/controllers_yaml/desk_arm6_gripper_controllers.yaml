# ros_control controllers of desk_arm6_gripper (ROS 1): PD position controllers (no integral, as
# the paper arm's) and the gripper's gripper_action_controller (effort interface: a position PID
# on the driven finger, the other following by its mimic, its effort clamped to max_effort, the
# spec's grip force limit).
# Gains: p holds each joint's worst gravity torque within about 0.02 rad (shoulder 12.1 N·m / 600,
# elbow 3.8 / 200, wrist pitch 0.3 / 20, forearm roll with the wrist pitched 0.34 / 20; p = 5 there
# sagged 0.047 rad, SimGripper.DeskArmGainsHoldRandomPoses), d near 0.5-0.8 of critical damping
# for the inertia the joint moves with the arm stretched out (shoulder 0.66 kg·m², elbow 0.12,
# wrist 0.0025, rolls 2e-4 to 5e-4), and d·timestep / inertia under 0.2 so the explicit PID is
# stable at the env's 1 ms timestep.
# Finger: both fingers (0.094 kg) move together; p = 1000 N/m saturates at 20 N beyond 0.02 m,
# d = 15 N·s/m gives a damping ratio of 15 / (2·sqrt(1000·0.094)) = 0.77.
joint_state_controller:
  type: joint_state_controller/JointStateController
  publish_rate: 50

waist_position_controller:
  type: effort_controllers/JointPositionController
  joint: waist
  pid: {p: 300.0, i: 0, d: 20.0}
shoulder_position_controller:
  type: effort_controllers/JointPositionController
  joint: shoulder
  pid: {p: 600.0, i: 0, d: 30.0}
elbow_position_controller:
  type: effort_controllers/JointPositionController
  joint: elbow
  pid: {p: 200.0, i: 0, d: 8.0}
forearm_roll_position_controller:
  type: effort_controllers/JointPositionController
  joint: forearm_roll
  pid: {p: 20.0, i: 0, d: 0.1}
wrist_pitch_position_controller:
  type: effort_controllers/JointPositionController
  joint: wrist_pitch
  pid: {p: 20.0, i: 0, d: 0.35}
flange_roll_position_controller:
  type: effort_controllers/JointPositionController
  joint: flange_roll
  pid: {p: 5.0, i: 0, d: 0.05}

gripper_controller:
  type: effort_controllers/GripperActionController
  joint: gripper_left_finger_joint
  gains:
    gripper_left_finger_joint: {p: 1000.0, i: 0, d: 15.0}
  max_effort: 20
  goal_tolerance: 0.001
  stall_velocity_threshold: 0.001
  stall_timeout: 1.0
