# URDF -> MJCF converter in three stages: urdfdom parse (urdf_reader), plain-struct IR
# (mjcf_ir, urdf_to_mjcf), MJCF writer on tinyxml2 (mjcf_writer); convert chains them.
add_library(armenv_convert STATIC
  collision_pass.cc
  convert.cc
  error.cc
  mesh_files.cc
  mjcf_writer.cc
  urdf_reader.cc
  urdf_to_mjcf.cc
  urdf_to_mjcf_actuators.cc
  urdf_to_mjcf_bodies.cc
)
target_include_directories(armenv_convert PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_convert
  PUBLIC armenv_urdfdom armenv_controllers
  PRIVATE armenv_urdf_log armenv_model armenv_textio armenv_core tinyxml2::tinyxml2 Eigen3::Eigen armenv_warnings)
