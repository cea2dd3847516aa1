armenv_add_test(flags_test SOURCES common/flags_test.cc LIBS armenv_cli)
armenv_add_test(render_cmd_test SOURCES armenv/render_cmd_test.cc LIBS armenv_render)
add_dependencies(render_cmd_test armenv)
armenv_add_test(model_cmd_test SOURCES armenv/model_cmd_test.cc LIBS nlohmann_json::nlohmann_json)
add_dependencies(model_cmd_test armenv)
armenv_add_test(input_files_test SOURCES armenv/input_files_test.cc)
add_dependencies(input_files_test armenv)

# rollout datasets read back with h5py as robomimic's and Minari's users read them
# (scripts/tests/test_rollout_datasets.py; skips when h5py or pytest is missing)
add_test(NAME rollout_datasets_py
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider scripts/tests/test_rollout_datasets.py
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(rollout_datasets_py PROPERTIES
  LABELS unit ENVIRONMENT "ARMENV_BUILD_DIR=${PROJECT_BINARY_DIR}" SKIP_RETURN_CODE 5)

armenv_add_test(rollout_cmd_test SOURCES armenv/rollout_cmd_test.cc LIBS ${HDF5_C_LIBRARIES})
target_include_directories(rollout_cmd_test SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
add_dependencies(rollout_cmd_test armenv)
armenv_add_test(sim_cli_test SOURCES armenv/sim_cli_test.cc LIBS nlohmann_json::nlohmann_json)
add_dependencies(sim_cli_test armenv)
armenv_add_test(tune_cli_test SOURCES armenv/tune_cli_test.cc LIBS armenv_controllers)
add_dependencies(tune_cli_test armenv)
armenv_add_test(dynamics_cli_test SOURCES armenv/dynamics_cli_test.cc LIBS nlohmann_json::nlohmann_json)
add_dependencies(dynamics_cli_test armenv)
armenv_add_test(urdf2mjcf_cli_test SOURCES urdf2mjcf/urdf2mjcf_cli_test.cc
  LIBS armenv_convert armenv_convert_testing)
add_dependencies(urdf2mjcf_cli_test urdf2mjcf)
# issue 27: armenv sysid excite / fit end to end
armenv_add_test(sysid_cmd_test SOURCES armenv/sysid_cmd_test.cc
  LIBS armenv_rollout armenv_dynamics_load armenv_model armenv_net nlohmann_json::nlohmann_json
  ${HDF5_C_LIBRARIES})
target_include_directories(sysid_cmd_test SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
add_dependencies(sysid_cmd_test armenv)
