# ground floor: what every other layer may use, and which uses nothing of armenv above it.
#   io/          the one reader of input files, atomic output files, shortest round-trip number
#                text, and the one YAML loader (duplicate keys refused, size/nodes/depth
#                bounded; armenv_yaml)
#   kinematics/  DH transforms, forward kinematics, geometric Jacobians (Eigen only)
#   mujoco/      MuJoCo handles, error/warning handlers, version check, the collision prefilter
#   vocab/       the shared vocabulary: StatusCode/StatusError, ActionMode, JointType, FNV-1a
#                (header only, numbered as on the wire)
#   urdf/        urdfdom's parser with its console_bridge log captured (one capture, one mutex)
add_library(armenv_textio STATIC io/input_file.cc io/output_file.cc io/text_io.cc)
target_include_directories(armenv_textio PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_textio PRIVATE armenv_warnings)

add_library(armenv_yaml STATIC io/yaml_input.cc)
target_include_directories(armenv_yaml PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_yaml PUBLIC yaml-cpp PRIVATE armenv_warnings)

add_library(armenv_kinematics STATIC kinematics/dh.cc)
target_include_directories(armenv_kinematics PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_kinematics PUBLIC Eigen3::Eigen PRIVATE armenv_warnings)

add_library(armenv_core STATIC mujoco/mujoco_handles.cc mujoco/collision_prefilter.cc)
target_include_directories(armenv_core PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_core PUBLIC mujoco::mujoco PRIVATE armenv_textio armenv_warnings)

add_library(armenv_vocab INTERFACE)
target_include_directories(armenv_vocab INTERFACE ${ARMENV_INCLUDES})

find_package(console_bridge REQUIRED)
add_library(armenv_urdf_log STATIC urdf/urdfdom_log.cc)
target_include_directories(armenv_urdf_log PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_urdf_log
  PUBLIC armenv_urdfdom PRIVATE console_bridge::console_bridge armenv_warnings)

# the whole ground floor as one target (armenv::base; public header <armenv/base.h>)
add_library(armenv_base INTERFACE)
target_link_libraries(armenv_base
  INTERFACE armenv_textio armenv_yaml armenv_kinematics armenv_core armenv_vocab)
