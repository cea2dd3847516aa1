model_name: "env_arm5"
task: "none"
physics_timestep: 0.001
control_timestep: 0.02
max_episode_steps: 500
joint_names: ["joint1", "joint2", "joint3", "joint4", "joint5"]
position_limited: [1, 1, 1, 1, 0]
position_lower: [-3.0, -2.0, -2.5, -2.5, -.inf]
position_upper: [3.0, 2.0, 2.5, 2.5, .inf]
velocity_limit: [0.0, 0.0, 0.0, 0.0, 0.0]
effort_limit: [40.0, 80.0, 60.0, 20.0, 5.0]
modes:
  - {id: 2, name: "torque", unit: "N·m|N", low: [-40.0, -80.0, -60.0, -20.0, -5.0], high: [40.0, 80.0, 60.0, 20.0, 5.0]}
  - {id: 1, name: "position", unit: "rad|m", low: [-3.0, -2.0, -2.5, -2.5, -3.141592653589793], high: [3.0, 2.0, 2.5, 2.5, 3.141592653589793]}
  - {id: 4, name: "normalized_torque", unit: "1 = the effort limit", low: [-1.0, -1.0, -1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0, 1.0, 1.0]}
  - {id: 3, name: "normalized_position", unit: "1 = the joint's range", low: [-1.0, -1.0, -1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0, 1.0, 1.0]}
  - {id: 5, name: "ee_delta_pos", unit: "1 = ee_step m", low: [-1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0]}
  - {id: 6, name: "ee_pos", unit: "-1..1 = workspace_low..workspace_high m", low: [-1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0]}
  - {id: 8, name: "ee_delta_cyl", unit: "1 = ee_step m (radius, height), ee_rot_step rad (turn about the base)", low: [-1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0]}
  - {id: 9, name: "osc_pos", unit: "1 = ee_step m", low: [-1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0]}
ee_step: 0.02825
ee_rot_step: 0.05
workspace_low: [-1.1300000000000001, -1.1300000000000001, -1.1300000000000001]
workspace_high: [1.1300000000000001, 1.1300000000000001, 1.1300000000000001]
observation:
  - {name: "qpos", unit: "rad|m", low: [-3.5, -2.5, -3.0, -3.0, -.inf, -.inf, -.inf, -.inf, -1.0, -1.0, -1.0, -1.0], high: [3.5, 2.5, 3.0, 3.0, .inf, .inf, .inf, .inf, 1.0, 1.0, 1.0, 1.0]}
  - {name: "qvel", unit: "rad/s|m/s", low: [-.inf, -.inf, -.inf, -.inf, -.inf, -.inf, -.inf, -.inf, -.inf, -.inf, -.inf], high: [.inf, .inf, .inf, .inf, .inf, .inf, .inf, .inf, .inf, .inf, .inf]}
  - {name: "effort", unit: "N·m|N", low: [-40.0, -80.0, -60.0, -20.0, -5.0], high: [40.0, 80.0, 60.0, 20.0, 5.0]}
  - {name: "pid_error", unit: "rad|m", low: [-6.5, -4.5, -5.5, -5.5, -3.141592653589793], high: [6.5, 4.5, 5.5, 5.5, 3.141592653589793]}
  - {name: "ee_pos", unit: "m", low: [-1.1300000000000001, -1.1300000000000001, -1.1300000000000001], high: [1.1300000000000001, 1.1300000000000001, 1.1300000000000001]}
  - {name: "object_pos", unit: "m", low: [-.inf, -.inf, -.inf], high: [.inf, .inf, .inf]}
  - {name: "object_quat", unit: "1", low: [-1.0, -1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0, 1.0]}
  - {name: "object_linvel", unit: "m/s", low: [-.inf, -.inf, -.inf], high: [.inf, .inf, .inf]}
  - {name: "object_angvel", unit: "rad/s", low: [-.inf, -.inf, -.inf], high: [.inf, .inf, .inf]}
  - {name: "object_rel_pos", unit: "m", low: [-.inf, -.inf, -.inf], high: [.inf, .inf, .inf]}
  - {name: "target", unit: "rad|m", low: [], high: []}
  - {name: "time", unit: "s", low: [0.0], high: [10.001]}
  - {name: "episode_step", unit: "steps", low: [0.0], high: [500.0]}
reset_options:
  - {name: "q_joint1", unit: "rad", low: -3.0, high: 3.0}
  - {name: "q_joint2", unit: "rad", low: -2.0, high: 2.0}
  - {name: "q_joint3", unit: "rad", low: -2.5, high: 2.5}
  - {name: "q_joint4", unit: "rad", low: -2.5, high: 2.5}
  - {name: "q_joint5", unit: "rad", low: -6.283185307179586, high: 6.283185307179586}
  - {name: "object_cube_x", unit: "m", low: -1.1300000000000001, high: 1.1300000000000001}
  - {name: "object_cube_y", unit: "m", low: -1.1300000000000001, high: 1.1300000000000001}
  - {name: "object_cube_z", unit: "m", low: -1.1300000000000001, high: 1.1300000000000001}
  - {name: "object_cube_yaw", unit: "rad", low: -3.141592653589793, high: 3.141592653589793}
image_width: 0
image_height: 0
camera: ""
goal_achieved_field: ""
goal_desired_field: ""
goal_reward: "task"
goal_threshold: 0.0
goal_terminates: false
