# simulation layer. each area is its own library in its own subfolder:
#   core/        MuJoCo handles, error/warning handlers, version check
#   kinematics/  DH transforms, FK, Jacobians (Eigen only)
#   dynamics/    tree model, Lagrange-Euler, RNEA, direct dynamics (Eigen only)
#   sim/         PID, env (model/data split), tasks, batch
#   net/         LCM server and C++ client
#   tune/        step metrics, Ziegler-Nichols, refinement
#   render/      headless EGL rendering
foreach(area core kinematics dynamics sim net tune render)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
