model_name: "toy"
task: "none"
physics_timestep: 0.001
control_timestep: 0.02
max_episode_steps: 20
joint_names: ["j1", "j2", "j3", "j4"]
position_limited: [1, 1, 1, 1]
position_lower: [-3.0, -3.0, -3.0, -3.0]
position_upper: [3.0, 3.0, 3.0, 3.0]
velocity_limit: [0.0, 0.0, 0.0, 0.0]
effort_limit: [100.0, 100.0, 100.0, 100.0]
modes:
  - {id: 1, name: "position", unit: "rad|m", low: [-3.0, -3.0, -3.0, -3.0], high: [3.0, 3.0, 3.0, 3.0]}
  - {id: 2, name: "torque", unit: "N·m|N", low: [-100.0, -100.0, -100.0, -100.0], high: [100.0, 100.0, 100.0, 100.0]}
ee_step: 0.0
ee_rot_step: 0.0
workspace_low: [0.0, 0.0, 0.0]
workspace_high: [0.0, 0.0, 0.0]
observation:
  - {name: "qpos", unit: "", low: [-.inf, -.inf, -.inf, -.inf], high: [.inf, .inf, .inf, .inf]}
  - {name: "episode_step", unit: "", low: [-.inf], high: [.inf]}
reset_options:
  - {name: "q0", unit: "rad", low: -3.0, high: 3.0}
image_width: 0
image_height: 0
camera: ""
goal_achieved_field: ""
goal_desired_field: ""
goal_reward: "task"
goal_threshold: 0.0
goal_terminates: false
