# libFuzzer targets (built with -DARMENV_BUILD_FUZZERS=ON; run by scripts/tests.d/60-fuzz.sh)
# LCM server/client receive path (issue 6)
# (the protocol sources are compiled into the fuzzer so that libFuzzer sees their coverage)
armenv_add_fuzzer(net_dispatch_fuzzer
  SOURCES net_dispatch_fuzzer.cc
    ${PROJECT_SOURCE_DIR}/env/net/auth.cc ${PROJECT_SOURCE_DIR}/env/net/client.cc ${PROJECT_SOURCE_DIR}/env/net/protocol.cc
    ${PROJECT_SOURCE_DIR}/env/net/server.cc ${PROJECT_SOURCE_DIR}/env/net/server_spec.cc
    ${PROJECT_SOURCE_DIR}/env/net/spec_document.cc ${PROJECT_SOURCE_DIR}/env/net/transport.cc
    ${PROJECT_SOURCE_DIR}/env/net/wire.cc
  LIBS armenv_lcm_types Threads::Threads OpenSSL::Crypto yaml-cpp
  SECONDS 45)
# the spec document a client reads from any spec reply (issue 28)
armenv_add_fuzzer(spec_document_fuzzer
  SOURCES spec_document_fuzzer.cc ${PROJECT_SOURCE_DIR}/env/net/spec_document.cc
    ${PROJECT_SOURCE_DIR}/env/net/wire.cc
  LIBS armenv_lcm_types yaml-cpp
  SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/seeds/spec_document
  SECONDS 30)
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
armenv_add_fuzzer(urdf_convert_fuzzer
  SOURCES urdf_convert_fuzzer.cc
  LIBS armenv_convert armenv_core
  SEEDS ${CMAKE_CURRENT_SOURCE_DIR}/seeds/urdf
  SECONDS 45)
# in every build (not only with the fuzzers): the YAML seeds are inputs the readers accept
armenv_add_test(fuzz_seeds_parse_test SOURCES fuzz_seeds_test.cc
  LIBS armenv_sim armenv_model armenv_controllers)
