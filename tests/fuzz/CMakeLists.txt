# libFuzzer targets (built with -DARMENV_BUILD_FUZZERS=ON; run by scripts/tests.d/60-fuzz.sh)
armenv_add_fuzzer(controllers_yaml_fuzzer
  SOURCES controllers_yaml_fuzzer.cc
  LIBS armenv_sim
  SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/seeds/controllers_yaml
  SECONDS 20)
armenv_add_fuzzer(spec_fuzzer
  SOURCES spec_fuzzer.cc
  LIBS armenv_model
  SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/seeds/spec
  SECONDS 20)
