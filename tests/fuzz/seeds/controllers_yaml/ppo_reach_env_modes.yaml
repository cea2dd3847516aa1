# The paper arm's reach task as ppo_reach.py learns it (armenv serve --config THIS; the gains
# are ppo_reach_controllers.yaml): its default --policy env-cylindrical acts in the env's
# ee_delta_cyl mode, and the shaping is the task's, which every learner on this server sees.
# docs/agents.md, "An agent for reach", says why each value differs from the env's default.
control_period: 0.04            # the agent decides at 25 Hz; the PID still runs every 1 ms substep
max_episode_steps: 250          # 10 s: scripted_reach.py (ee_delta_cyl) succeeds 1.00 in 10 s, 0.22 in 3 s
gravity_compensation: true      # position targets are where the arm goes, not g(q)/p below it
task:
  kind: reach
  success_threshold: 0.05       # the reach task's default, m
  terminate_on_success: true    # success ends the episode (discount 0)
  collision_free_targets: true  # no targets that only a self-colliding pose reaches
  control_cost_weight: 0.001
  # the shaping, served by the task (ppo_reach.py adds none of its own):
  progress_weight: 40           # potential-based: 40 (0.99 phi(s') - phi(s)), phi = -distance
                                # (at 20 the median over 5 seeds was 0.93; docs/agents.md)
  progress_gamma: 0.99          # the learner's discount
  success_reward: 10            # on the step that succeeds
cartesian:
  ee_step: 0.2                  # m per step at |a| = 1 (radius, height)
  ee_rot_step: 0.2              # rad per step at |a| = 1 (the turn)
