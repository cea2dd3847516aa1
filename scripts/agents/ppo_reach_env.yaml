# The paper arm's reach task as ppo_reach.py learns it (armenv serve --config THIS). README,
# section "An agent for reach", says why each value differs from the env's default.
control_period: 0.04            # the agent decides at 25 Hz; the PID still runs every 1 ms substep
max_episode_steps: 250          # 10 s: scripted IK (ik_reach.py) succeeds 0.25 in 3 s, 0.83 in 10 s
gravity_compensation: true      # position targets are where the arm goes, not g(q)/p below it
task:
  kind: reach
  success_threshold: 0.05       # the README's default, m
  terminate_on_success: true    # success ends the episode (discount 0)
  collision_free_targets: true  # no targets that only a self-colliding pose reaches
  control_cost_weight: 0.001
