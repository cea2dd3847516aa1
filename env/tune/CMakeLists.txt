# armenv_tune: step metrics, Ziegler-Nichols (both methods), the empirical refinement, and the
# experiments they run (a linear test plant; one joint of a MuJoCo arm).
add_library(armenv_tune STATIC
  arm_plant.cc
  curves.cc
  linear_plant.cc
  reaction_curve.cc
  refine.cc
  samples.cc
  step_metrics.cc
  tuner.cc
  ultimate.cc
  zn_rules.cc
)
target_include_directories(armenv_tune PUBLIC ${ARMENV_INCLUDES})
target_link_libraries(armenv_tune PUBLIC Eigen3::Eigen armenv_sim armenv_textio PRIVATE armenv_warnings)
