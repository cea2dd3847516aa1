# benchmarks (run by hand, never by ctest): figures quoted in docs/performance.md as ratios
armenv_add_benchmark(net_bench SOURCES net_bench.cc LIBS armenv_net_sim)  # issue 6, LCM protocol
armenv_add_benchmark(pool_bench SOURCES pool_bench.cc LIBS armenv_net_sim)  # issue 15, pool
armenv_add_benchmark(render_bench SOURCES render_bench.cc LIBS armenv_render armenv_core)
armenv_add_benchmark(convert_bench SOURCES convert_bench.cc LIBS armenv_convert armenv_model)
find_package(orocos_kdl REQUIRED)
armenv_add_benchmark(dynamics_bench SOURCES dynamics_bench.cc
  LIBS armenv_dynamics_urdf armenv_core armenv_urdfdom ${orocos_kdl_LIBRARIES})
armenv_add_benchmark(sim_bench SOURCES sim_bench.cc LIBS armenv_sim)  # issue 16, randomisation costs
armenv_add_benchmark(cartesian_bench SOURCES cartesian_bench.cc LIBS armenv_sim)  # issue 24, Cartesian modes
