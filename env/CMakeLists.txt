# simulation layer, on base/ and mjcf/. each area is its own library in its own subfolder:
#   dynamics/    tree model, Lagrange-Euler, RNEA, direct dynamics (Eigen only)
#   sim/         PID, env (model/data split), tasks, batch
#   net/         LCM server and C++ client
#   tune/        step metrics, Ziegler-Nichols, refinement
#   render/      headless EGL rendering
#   sysid/       system identification: excitation, fit, replay (on dynamics and sim)
foreach(area dynamics sim net tune render sysid)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
