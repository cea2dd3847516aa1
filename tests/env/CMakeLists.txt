add_subdirectory(dynamics)  # issue 4's dynamics_* tests
# the LCM protocol tests (issue 6) live in their own list
add_subdirectory(net)
add_subdirectory(sysid)  # issue 27: system identification
armenv_add_test(render_test SOURCES render/render_test.cc LIBS armenv_render armenv_core Threads::Threads)
armenv_add_test(sim_pid_test SOURCES sim/sim_pid_test.cc LIBS armenv_sim)
armenv_add_test(sim_policy_test SOURCES sim/sim_policy_test.cc LIBS armenv_rollout)
armenv_add_test(sim_env_test SOURCES sim/sim_env_test.cc LIBS armenv_sim)
armenv_add_test(sim_batch_test SOURCES sim/sim_batch_test.cc LIBS armenv_sim)
armenv_add_test(sim_seed_action_test SOURCES sim/sim_seed_action_test.cc LIBS armenv_sim)
armenv_add_test(sim_rollout_test SOURCES sim/sim_rollout_test.cc LIBS armenv_rollout armenv_render ${HDF5_C_LIBRARIES})
target_include_directories(sim_rollout_test SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
armenv_add_test(sim_task_test SOURCES sim/sim_task_test.cc LIBS armenv_sim)
armenv_add_test(sim_seams_test SOURCES sim/sim_seams_test.cc LIBS armenv_sim)
armenv_add_test(sim_task_golden_test SOURCES sim/sim_task_golden_test.cc LIBS armenv_sim)
armenv_add_test(sim_task_registry_test SOURCES sim/sim_task_registry_test.cc LIBS armenv_sim)
armenv_add_test(sim_goal_test SOURCES sim/sim_goal_test.cc LIBS armenv_sim)
armenv_add_test(sim_scene_test SOURCES sim/sim_scene_test.cc LIBS armenv_sim)
armenv_add_test(sim_action_modes_test SOURCES sim/sim_action_modes_test.cc LIBS armenv_sim)
armenv_add_test(sim_gripper_test SOURCES sim/sim_gripper_test.cc LIBS armenv_sim)
armenv_add_test(sim_actuator_test SOURCES sim/sim_actuator_test.cc LIBS armenv_sim)
armenv_add_test(sim_randomize_test SOURCES sim/sim_randomize_test.cc LIBS armenv_sim)
armenv_add_test(render_video_test SOURCES render/render_video_test.cc LIBS armenv_render armenv_core)
armenv_add_test(render_camera_obs_test SOURCES render/render_camera_obs_test.cc LIBS armenv_sim armenv_render)
armenv_add_test(sim_paper_test SOURCES sim/sim_paper_test.cc LIBS armenv_rollout)
armenv_add_test(sim_gravity_test SOURCES sim/sim_gravity_test.cc sim/sim_reach_targets_test.cc LIBS armenv_sim)
armenv_add_test(tune_test
  SOURCES tune/tune_rules_test.cc tune/tune_metrics_test.cc tune/tune_zn_test.cc
    tune/tune_refine_test.cc tune/tune_arm_test.cc tune/tune_lag_test.cc tune/tune_samples_test.cc
  LIBS armenv_tune armenv_rollout)
