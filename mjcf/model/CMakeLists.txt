# armenv_model: robot spec (YAML) -> mass properties -> URDF text
add_library(armenv_model STATIC
  distribution.cc
  inertia.cc
  spec.cc
  spec_draw.cc
  table.cc
  urdf_writer.cc
)
target_include_directories(armenv_model PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_model
  PUBLIC Eigen3::Eigen armenv_textio armenv_kinematics
  PRIVATE armenv_yaml yaml-cpp tinyxml2::tinyxml2 armenv_warnings)
