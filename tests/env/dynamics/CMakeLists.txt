# dynamics_* tests (env/dynamics): properties, and cross-checks against MuJoCo and Orocos KDL
armenv_add_test(dynamics_properties_test SOURCES dynamics_properties_test.cc LIBS armenv_dynamics_urdf)
armenv_add_test(dynamics_mujoco_test SOURCES dynamics_mujoco_test.cc
  LIBS armenv_dynamics_urdf armenv_core armenv_convert)
armenv_add_test(dynamics_model_test SOURCES dynamics_model_test.cc
  LIBS armenv_dynamics armenv_dynamics_load)
find_package(orocos_kdl REQUIRED)  # test-only dependency: the KDL cross-check
armenv_add_test(dynamics_kdl_test SOURCES dynamics_kdl_test.cc
  LIBS armenv_dynamics_urdf armenv_urdfdom ${orocos_kdl_LIBRARIES})
find_package(console_bridge REQUIRED)
# the library's own sources again, with Eigen's run-time allocation check and assertions on
armenv_add_test(dynamics_noalloc_test
  SOURCES dynamics_noalloc_test.cc ${PROJECT_SOURCE_DIR}/env/dynamics/dynamics.cc
          ${PROJECT_SOURCE_DIR}/env/dynamics/model.cc ${PROJECT_SOURCE_DIR}/env/dynamics/urdf_model.cc
  LIBS Eigen3::Eigen armenv_urdf_log tinyxml2::tinyxml2 armenv_textio)
target_compile_definitions(dynamics_noalloc_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(dynamics_noalloc_test PRIVATE -UNDEBUG)
# issue 16: arms drawn from the spec through the whole pipeline
armenv_add_test(dynamics_drawn_test SOURCES dynamics_drawn_test.cc
  LIBS armenv_dynamics_urdf armenv_core armenv_convert armenv_model)
# issue 27: the inverse-dynamics regressor and the base parameters
armenv_add_test(dynamics_regressor_test SOURCES dynamics_regressor_test.cc
  LIBS armenv_dynamics_urdf armenv_model)
