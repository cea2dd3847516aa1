# dynamics_* tests (env/dynamics): properties, and cross-checks against MuJoCo and Orocos KDL
armenv_add_test(dynamics_properties_test SOURCES dynamics_properties_test.cc LIBS armenv_dynamics)
armenv_add_test(dynamics_mujoco_test SOURCES dynamics_mujoco_test.cc LIBS armenv_dynamics armenv_core)
