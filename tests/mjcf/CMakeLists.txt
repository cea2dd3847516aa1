if(TARGET armenv_model)
  armenv_add_test(spec_test SOURCES model/spec_test.cc LIBS armenv_model)
  armenv_add_test(table_test SOURCES model/table_test.cc LIBS armenv_model)
  armenv_add_test(inertia_test SOURCES model/inertia_test.cc LIBS armenv_model)
  armenv_add_test(urdf_writer_test SOURCES model/urdf_writer_test.cc LIBS armenv_model armenv_urdfdom)
endif()

# URDF -> MJCF converter (mjcf/convert): test data in tests/testdata, MuJoCo's own URDF import
# as the reference, the corpus in ../shared/urdf_corpus when present
add_library(armenv_convert_testing STATIC convert/convert_test_util.cc)
target_include_directories(armenv_convert_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(armenv_convert_testing PUBLIC
  ARMENV_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ARMENV_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(armenv_convert_testing PUBLIC armenv_core GTest::gtest Eigen3::Eigen
  PRIVATE armenv_warnings)
armenv_add_test(convert_test SOURCES convert/convert_test.cc
  LIBS armenv_convert armenv_convert_testing armenv_textio)
armenv_add_test(convert_corpus_test SOURCES convert/convert_corpus_test.cc
  LIBS armenv_convert armenv_convert_testing)
armenv_add_test(paper_arm5_mjcf_test SOURCES convert/paper_arm5_mjcf_test.cc
  LIBS armenv_convert armenv_convert_testing armenv_controllers)
add_dependencies(paper_arm5_mjcf_test urdf2mjcf)
armenv_add_test(gripper_mjcf_test SOURCES convert/gripper_mjcf_test.cc
  LIBS armenv_convert armenv_convert_testing armenv_controllers armenv_model)
add_dependencies(gripper_mjcf_test urdf2mjcf)
armenv_add_test(convert_limits_test SOURCES convert/convert_limits_test.cc
  LIBS armenv_convert armenv_convert_testing)
armenv_add_test(collision_pass_test SOURCES convert/collision_pass_test.cc
  LIBS armenv_convert armenv_convert_testing)
armenv_add_test(controllers_test SOURCES controllers/controllers_test.cc LIBS armenv_controllers)
