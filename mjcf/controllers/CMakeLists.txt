# ros_control controller YAML (joint_state_controller, effort_controllers/JointPositionController):
# parsing with control_toolbox's gain rules, and writing. Used by the env, urdf2mjcf and the tuner.
add_library(armenv_controllers STATIC ros_controllers.cc)
target_include_directories(armenv_controllers PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_controllers PUBLIC armenv_textio PRIVATE armenv_yaml yaml-cpp armenv_warnings)
