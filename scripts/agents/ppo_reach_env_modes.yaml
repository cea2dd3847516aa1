# The paper arm's reach task as ppo_reach.py --policy env-cylindrical / env-cartesian learns it
# (armenv serve --config THIS): ppo_reach_env.yaml with the shaping served by the task instead of
# added by the learner, and the env's Cartesian scale. README, "An agent for reach".
control_period: 0.04            # the agent decides at 25 Hz; the PID still runs every 1 ms substep
max_episode_steps: 250          # 10 s: scripted IK (ik_reach.py) succeeds 0.25 in 3 s, 0.83 in 10 s
gravity_compensation: true      # position targets are where the arm goes, not g(q)/p below it
task:
  kind: reach
  success_threshold: 0.05       # the README's default, m
  terminate_on_success: true    # success ends the episode (discount 0)
  collision_free_targets: true  # no targets that only a self-colliding pose reaches
  control_cost_weight: 0.001
  # the shaping the client-side policies add on the learner's side, served by the task:
  progress_weight: 20           # potential-based: 20 (0.99 phi(s') - phi(s)), phi = -distance
  progress_gamma: 0.99          # the learner's discount
  success_reward: 10            # on the step that succeeds
cartesian:
  ee_step: 0.2                  # m per step at |a| = 1 (radius, height), the client-side scale
  ee_rot_step: 0.2              # rad per step at |a| = 1 (the turn), the client-side scale
