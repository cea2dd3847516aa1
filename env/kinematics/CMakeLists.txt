# armenv_kinematics: DH transforms, forward kinematics, geometric Jacobians (Eigen only)
add_library(armenv_kinematics STATIC dh.cc)
target_include_directories(armenv_kinematics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(armenv_kinematics PUBLIC Eigen3::Eigen PRIVATE armenv_warnings)
