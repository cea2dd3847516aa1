# LCM protocol tests: wire validation, server and client over memq://
armenv_add_test(net_wire_test SOURCES net_wire_test.cc LIBS armenv_net)
armenv_add_test(net_flat_msgs_test SOURCES net_flat_msgs_test.cc LIBS armenv_net)
armenv_add_test(net_server_test SOURCES net_server_test.cc LIBS armenv_net)
armenv_add_test(net_sim_test SOURCES net_sim_test.cc LIBS armenv_net_sim)
armenv_add_test(net_image_test SOURCES net_image_test.cc LIBS armenv_net_sim)
# the trust tests by topic, one binary (net_trust_util.h holds what they share)
armenv_add_test(net_trust_test
  SOURCES net_trust_requests_test.cc net_trust_auth_test.cc net_trust_forged_test.cc
          net_trust_identity_test.cc
  LIBS armenv_net)
armenv_add_test(net_spec_document_test SOURCES net_spec_document_test.cc LIBS armenv_net)  # issue 28
armenv_add_test(net_discovery_test SOURCES net_discovery_test.cc LIBS armenv_net)
armenv_add_test(net_pool_test SOURCES net_pool_test.cc LIBS armenv_net_sim)
armenv_add_test(net_randomize_test SOURCES net_randomize_test.cc LIBS armenv_net_sim)  # issue 16
armenv_add_test(net_joint_state_log_test SOURCES net_joint_state_log_test.cc LIBS armenv_net_sim)  # issue 27

# the validator's schemas come from .lcm files alone: a test-only type, generated like
# armenv_msgs' (lcm-gen for its C++ class, lcm_schema_gen for its schema)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(probe_dir ${CMAKE_CURRENT_BINARY_DIR}/probe)
set(probe_lcm ${PROJECT_SOURCE_DIR}/tests/testdata/wire_probe_t.lcm)
add_custom_command(
  OUTPUT ${probe_dir}/armenv_test_msgs/wire_probe_t.hpp ${probe_dir}/armenv_test_msgs/wire_schemas.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${probe_dir}/armenv_test_msgs
  COMMAND ${LCM_GEN} --cpp --cpp-hpath ${probe_dir} ${probe_lcm}
  COMMAND ${Python3_EXECUTABLE} ${ARMENV_LCM_SCHEMA_GEN} --all ProbeSchemas
          ${probe_dir}/armenv_test_msgs/wire_schemas.h ${probe_lcm}
  DEPENDS ${probe_lcm} ${ARMENV_LCM_SCHEMA_GEN}
  COMMENT "lcm-gen and lcm_schema_gen armenv_test_msgs (wire_probe_t)"
  VERBATIM)
add_custom_target(net_wire_probe_gen DEPENDS ${probe_dir}/armenv_test_msgs/wire_schemas.h)
armenv_add_test(net_wire_generated_test SOURCES net_wire_generated_test.cc LIBS armenv_net)
add_dependencies(net_wire_generated_test net_wire_probe_gen)
target_include_directories(net_wire_generated_test SYSTEM PRIVATE ${probe_dir})
# (lcm-gen's decode() of this type reads its hash through an out-parameter GCC 12 cannot follow)
target_compile_options(net_wire_generated_test PRIVATE -Wno-maybe-uninitialized)
