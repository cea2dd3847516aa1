# ground floor: what every other layer may use, and which uses nothing of armenv above it.
#   io/          the one reader of input files, shortest round-trip number text
#   kinematics/  DH transforms, forward kinematics, geometric Jacobians (Eigen only)
#   mujoco/      MuJoCo handles, error/warning handlers, version check
add_library(armenv_textio STATIC io/input_file.cc io/text_io.cc)
target_include_directories(armenv_textio PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_textio PRIVATE armenv_warnings)

add_library(armenv_kinematics STATIC kinematics/dh.cc)
target_include_directories(armenv_kinematics PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_kinematics PUBLIC Eigen3::Eigen PRIVATE armenv_warnings)

add_library(armenv_core STATIC mujoco/mujoco_handles.cc)
target_include_directories(armenv_core PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_core PUBLIC mujoco::mujoco PRIVATE armenv_textio armenv_warnings)

# the whole ground floor as one target (armenv::base; public header <armenv/base.h>)
add_library(armenv_base INTERFACE)
target_link_libraries(armenv_base INTERFACE armenv_textio armenv_kinematics armenv_core)
