# thin main()s: flag parsing and printing only; the work is in the libraries.
add_library(armenv_cli STATIC common/flags.cc common/command.cc)
target_include_directories(armenv_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(armenv_cli PUBLIC armenv_textio PRIVATE armenv_warnings)

# armenv: one command, subcommands registered by the files below (ARMENV_COMMAND); it needs every
# optional part of the libraries
if(NOT ARMENV_MISSING)
  add_executable(armenv
    armenv/main.cc
    armenv/dynamics_cmd.cc
    armenv/model_cmd.cc
    armenv/render_cmd.cc
    armenv/rollout_cmd.cc
    armenv/bench_cmd.cc
    armenv/tune_cmd.cc
    armenv/curves_cmd.cc
    armenv/serve_cmd.cc
    armenv/agent_cmd.cc
    armenv/sysid_cmd.cc
  )
  # model (spec, DH table), dynamics, render, rollout, bench, tune and curves, serve and agent
  target_link_libraries(armenv PRIVATE
    armenv_cli armenv_model armenv_kinematics armenv_dynamics_load armenv_render armenv_rollout
    armenv_tune armenv_net_sim armenv_sysid nlohmann_json::nlohmann_json armenv_warnings)
  install(TARGETS armenv RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/urdf2mjcf/CMakeLists.txt)
  add_subdirectory(urdf2mjcf)
endif()

# `import armenv` (docs/python_module.md)
if(ARMENV_BUILD_PYTHON)
  add_subdirectory(python)
endif()
