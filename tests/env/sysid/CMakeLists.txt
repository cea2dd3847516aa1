# issue 27: system identification (env/sysid)
if(NOT ARMENV_HAVE_ROLLOUT)
  return()
endif()
armenv_add_test(sysid_excite_test SOURCES sysid_excite_test.cc
  LIBS armenv_sysid armenv_dynamics_load)
armenv_add_test(sysid_fit_test SOURCES sysid_fit_test.cc LIBS armenv_sysid armenv_textio)
armenv_add_test(sysid_lag_test SOURCES sysid_lag_test.cc LIBS armenv_sysid)
