# rigid-body dynamics of kinematic trees: Eigen only, no MuJoCo (cross-checked against it in tests)
add_library(armenv_dynamics STATIC
  model.cc
  dynamics.cc
  regressor.cc
)
target_include_directories(armenv_dynamics PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_dynamics PUBLIC Eigen3::Eigen PRIVATE armenv_warnings)
# -O3 over the build type's -O2: GCC 12 then inlines Eigen's fixed-size products in the
# recursions, which measured 1.4-2x faster (RNEA 1.20 -> 0.70 us on the paper arm)
target_compile_options(armenv_dynamics PRIVATE $<$<NOT:$<CONFIG:Debug>>:-O3>)

# URDF file or text => model (urdfdom, tinyxml2, console_bridge): its own target, so the
# algorithms above link nothing but Eigen
find_package(console_bridge REQUIRED)
add_library(armenv_dynamics_urdf STATIC urdf_model.cc)
target_link_libraries(armenv_dynamics_urdf
  PUBLIC armenv_dynamics
  PRIVATE armenv_textio armenv_urdf_log tinyxml2::tinyxml2 armenv_warnings)

# spec (.yaml) or URDF file => model, for the CLI and tests (adds the spec reader's dependencies)
add_library(armenv_dynamics_load STATIC load.cc)
target_link_libraries(armenv_dynamics_load PUBLIC armenv_dynamics_urdf PRIVATE armenv_model armenv_warnings)
