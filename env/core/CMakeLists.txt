# MuJoCo handles and process-wide set-up shared by every layer that touches MuJoCo.
add_library(armenv_core STATIC mujoco_handles.cc)
target_include_directories(armenv_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(armenv_core PUBLIC mujoco::mujoco PRIVATE armenv_textio armenv_warnings)
