# system identification (armenv sysid): excitation design, the fit of the base parameters, the
# replay of the fitted model against held-out data and the fitted spec
if(NOT ARMENV_HAVE_ROLLOUT)
  return()
endif()
add_library(armenv_sysid STATIC excite.cc play.cc fit.cc lag.cc replay.cc spec_out.cc)
target_include_directories(armenv_sysid PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_sysid
  PUBLIC armenv_dynamics armenv_dynamics_urdf armenv_rollout armenv_model
  PRIVATE armenv_convert yaml-cpp armenv_warnings)
