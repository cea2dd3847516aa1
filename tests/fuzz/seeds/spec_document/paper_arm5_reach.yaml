model_name: "paper_arm5"
task: "reach"
physics_timestep: 0.001
control_timestep: 0.04
max_episode_steps: 100
joint_names: ["base_link_link_01", "link_01_link_02", "link_02_link_03", "link_03_link_04", "link_04_link_05"]
position_limited: [1, 1, 1, 1, 0]
position_lower: [-3.141592653589793, -0.25, -2.6, -2.6, -.inf]
position_upper: [3.141592653589793, 3.391592653589793, 2.6, 2.6, .inf]
velocity_limit: [2.0, 2.0, 2.0, 2.0, 3.0]
effort_limit: [2000.0, 5000.0, 2500.0, 800.0, 100.0]
modes:
  - {id: 2, name: "torque", unit: "N·m|N", low: [-2000.0, -5000.0, -2500.0, -800.0, -100.0], high: [2000.0, 5000.0, 2500.0, 800.0, 100.0]}
  - {id: 1, name: "position", unit: "rad|m", low: [-3.141592653589793, -0.25, -2.6, -2.6, -3.141592653589793], high: [3.141592653589793, 3.391592653589793, 2.6, 2.6, 3.141592653589793]}
  - {id: 4, name: "normalized_torque", unit: "1 = the effort limit", low: [-1.0, -1.0, -1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0, 1.0, 1.0]}
  - {id: 3, name: "normalized_position", unit: "1 = the joint's range", low: [-1.0, -1.0, -1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0, 1.0, 1.0]}
  - {id: 5, name: "ee_delta_pos", unit: "1 = ee_step m", low: [-1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0]}
  - {id: 6, name: "ee_pos", unit: "-1..1 = workspace_low..workspace_high m", low: [-1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0]}
  - {id: 8, name: "ee_delta_cyl", unit: "1 = ee_step m (radius, height), ee_rot_step rad (turn about the base)", low: [-1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0]}
  - {id: 9, name: "osc_pos", unit: "1 = ee_step m", low: [-1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0]}
ee_step: 0.19250000000000003
ee_rot_step: 0.1
workspace_low: [-3.8500000000000005, -3.8500000000000005, -3.8500000000000005]
workspace_high: [3.8500000000000005, 3.8500000000000005, 3.8500000000000005]
observation:
  - {name: "qpos", unit: "rad|m", low: [-3.641592653589793, -0.75, -3.1, -3.1, -.inf], high: [3.641592653589793, 3.891592653589793, 3.1, 3.1, .inf]}
  - {name: "qvel", unit: "rad/s|m/s", low: [-.inf, -.inf, -.inf, -.inf, -.inf], high: [.inf, .inf, .inf, .inf, .inf]}
  - {name: "effort", unit: "N·m|N", low: [-2000.0, -5000.0, -2500.0, -800.0, -100.0], high: [2000.0, 5000.0, 2500.0, 800.0, 100.0]}
  - {name: "pid_error", unit: "rad|m", low: [-6.783185307179586, -4.141592653589793, -5.7, -5.7, -3.141592653589793], high: [6.783185307179586, 4.141592653589793, 5.7, 5.7, 3.141592653589793]}
  - {name: "ee_pos", unit: "m", low: [-3.8500000000000005, -3.8500000000000005, -3.8500000000000005], high: [3.8500000000000005, 3.8500000000000005, 3.8500000000000005]}
  - {name: "target", unit: "m", low: [-3.8500000000000005, -3.8500000000000005, -3.8500000000000005], high: [3.8500000000000005, 3.8500000000000005, 3.8500000000000005]}
  - {name: "time", unit: "s", low: [0.0], high: [4.001]}
  - {name: "episode_step", unit: "steps", low: [0.0], high: [100.0]}
reset_options:
  - {name: "target_x", unit: "m", low: -3.8500000000000005, high: 3.8500000000000005}
  - {name: "target_y", unit: "m", low: -3.8500000000000005, high: 3.8500000000000005}
  - {name: "target_z", unit: "m", low: -3.8500000000000005, high: 3.8500000000000005}
  - {name: "q_base_link_link_01", unit: "rad", low: -3.141592653589793, high: 3.141592653589793}
  - {name: "q_link_01_link_02", unit: "rad", low: -0.25, high: 3.391592653589793}
  - {name: "q_link_02_link_03", unit: "rad", low: -2.6, high: 2.6}
  - {name: "q_link_03_link_04", unit: "rad", low: -2.6, high: 2.6}
  - {name: "q_link_04_link_05", unit: "rad", low: -6.283185307179586, high: 6.283185307179586}
image_width: 0
image_height: 0
camera: ""
goal_achieved_field: "ee_pos"
goal_desired_field: "target"
goal_reward: "sparse"
goal_threshold: 0.05
goal_terminates: false
