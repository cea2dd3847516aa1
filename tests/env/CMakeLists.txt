armenv_add_test(mujoco_handles_test SOURCES mujoco_handles_test.cc LIBS armenv_core)
include(${CMAKE_CURRENT_SOURCE_DIR}/dynamics_tests.cmake)  # issue 4's dynamics_* tests
# the LCM protocol tests (issue 6) live in their own list
include(${CMAKE_CURRENT_SOURCE_DIR}/net_tests.cmake)
armenv_add_test(controllers_test SOURCES controllers_test.cc LIBS armenv_controllers)
armenv_add_test(render_test SOURCES render_test.cc LIBS armenv_render armenv_core Threads::Threads)
armenv_add_test(sim_pid_test SOURCES sim_pid_test.cc LIBS armenv_sim)
armenv_add_test(sim_policy_test SOURCES sim_policy_test.cc LIBS armenv_rollout)
armenv_add_test(sim_env_test SOURCES sim_env_test.cc LIBS armenv_sim)
armenv_add_test(sim_batch_test SOURCES sim_batch_test.cc LIBS armenv_sim)
armenv_add_test(sim_seed_action_test SOURCES sim_seed_action_test.cc LIBS armenv_sim)
armenv_add_test(sim_rollout_test SOURCES sim_rollout_test.cc LIBS armenv_rollout armenv_render ${HDF5_C_LIBRARIES})
target_include_directories(sim_rollout_test SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
armenv_add_test(sim_task_test SOURCES sim_task_test.cc LIBS armenv_sim)
armenv_add_test(sim_seams_test SOURCES sim_seams_test.cc LIBS armenv_sim)
armenv_add_test(sim_cli_test SOURCES sim_cli_test.cc LIBS nlohmann_json::nlohmann_json)
add_dependencies(sim_cli_test armenv)
armenv_add_test(render_video_test SOURCES render_video_test.cc LIBS armenv_render armenv_core)
armenv_add_test(render_camera_obs_test SOURCES render_camera_obs_test.cc LIBS armenv_sim armenv_render)
armenv_add_test(kinematics_test SOURCES kinematics_test.cc LIBS armenv_kinematics)
armenv_add_test(sim_paper_test SOURCES sim_paper_test.cc LIBS armenv_rollout)
armenv_add_test(sim_gravity_test SOURCES sim_gravity_test.cc sim_reach_targets_test.cc LIBS armenv_sim)
armenv_add_test(tune_test
  SOURCES tune_rules_test.cc tune_metrics_test.cc tune_zn_test.cc tune_refine_test.cc
    tune_arm_test.cc tune_lag_test.cc
  LIBS armenv_tune armenv_rollout)
armenv_add_test(tune_cli_test SOURCES tune_cli_test.cc LIBS armenv_controllers)
add_dependencies(tune_cli_test armenv)
