# GoogleTest suite, mirroring the source folders.
find_package(GTest REQUIRED)
include(GoogleTest)

# armenv_add_test(NAME SOURCES a.cc b.cc LIBS lib1 lib2 [LABELS l])
# one gtest binary; its cases are discovered so ctest reports each one.
function(armenv_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main armenv_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    ARMENV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ARMENV_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    DISCOVERY_TIMEOUT 120
    PROPERTIES LABELS "${T_LABELS}" ENVIRONMENT "ARMENV_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

# armenv_add_fuzzer(NAME SOURCES a.cc LIBS l1 [SEEDS dir] [SECONDS n])
# a libFuzzer target (only with -DARMENV_BUILD_FUZZERS=ON and clang, usually with
# -DARMENV_SANITIZE=ON). scripts/tests.d/60-fuzz.sh builds `armenv_fuzzers` and runs each one
# for its bounded time; the list it runs is written to ${PROJECT_BINARY_DIR}/fuzzers.txt.
if(ARMENV_BUILD_FUZZERS)
  add_custom_target(armenv_fuzzers)
  file(WRITE ${PROJECT_BINARY_DIR}/fuzzers.txt "")
endif()
function(armenv_add_fuzzer name)
  if(NOT ARMENV_BUILD_FUZZERS)
    return()
  endif()
  cmake_parse_arguments(F "" "SEEDS;SECONDS" "SOURCES;LIBS" ${ARGN})
  if(NOT F_SECONDS)
    set(F_SECONDS 30)
  endif()
  add_executable(${name} ${F_SOURCES})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE ARMENV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  add_dependencies(armenv_fuzzers ${name})
  file(APPEND ${PROJECT_BINARY_DIR}/fuzzers.txt "${name} ${F_SECONDS} ${F_SEEDS}\n")
endfunction()

# armenv_add_benchmark(NAME SOURCES a.cc LIBS l1): a Google Benchmark program in build/bin,
# run by hand (never by ctest): docs/performance.md quotes their figures as ratios.
if(ARMENV_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
function(armenv_add_benchmark name)
  if(NOT ARMENV_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} benchmark::benchmark armenv_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE ARMENV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

# the layers of the source folders (scripts/tests/check_layers.py): no folder includes one above
# or beside it; the second test shows the check catches such includes
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layers_test
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/tests/check_layers.py ${PROJECT_SOURCE_DIR})
add_test(NAME layers_self_test
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/tests/check_layers.py --self-test)
set_tests_properties(layers_test layers_self_test PROPERTIES LABELS unit)

# the installed package used from outside (cmake --install into a fresh prefix, find_package,
# a small consumer built and run: scripts/tests/package_test.sh, tests/package)
add_test(NAME package_test
  COMMAND sh ${PROJECT_SOURCE_DIR}/scripts/tests/package_test.sh ${PROJECT_BINARY_DIR}
    ${PROJECT_SOURCE_DIR})
set_tests_properties(package_test PROPERTIES LABELS package TIMEOUT 300)

# one status and mode vocabulary (scripts/tests/test_vocabulary.py): base/vocab's enums, the
# .lcm constants and the Python client's tables number and name them alike
# (armenv_client needs the compiled module armenv)
if(ARMENV_BUILD_PYTHON)
  add_test(NAME vocabulary_py
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider scripts/tests/test_vocabulary.py
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(vocabulary_py PROPERTIES
    LABELS unit ENVIRONMENT "ARMENV_BUILD_DIR=${PROJECT_BINARY_DIR}")
endif()

# the goal envs' arithmetic (scripts/tests/test_goal.py): index-order goal distance, the Dict
# layout, bad goals (issue 26); scripts/tests/test_goal_env.py checks it against a server
# (armenv_client needs the compiled module armenv)
if(ARMENV_BUILD_PYTHON)
  add_test(NAME goal_py
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider scripts/tests/test_goal.py
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(goal_py PROPERTIES
    LABELS unit ENVIRONMENT "ARMENV_BUILD_DIR=${PROJECT_BINARY_DIR}")
endif()

# the Python client's reading of a spec document (scripts/tests/test_spec_document.py): the
# committed documents, an entry it has no code for, forged documents (issue 28)
# (armenv_client needs the compiled module armenv)
if(ARMENV_BUILD_PYTHON)
  add_test(NAME spec_document_py
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider scripts/tests/test_spec_document.py
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(spec_document_py PROPERTIES
    LABELS unit ENVIRONMENT "ARMENV_BUILD_DIR=${PROJECT_BINARY_DIR}")
endif()

# scripts/agents/plot_curves.py (several runs' learning curves in one PNG; skips without
# python3-matplotlib)
add_test(NAME plot_curves_py
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider scripts/tests/test_plot_curves.py
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(plot_curves_py PROPERTIES LABELS unit)

# scripts/plot_sysid.py (sysid fit's held-out figure; skips without python3-matplotlib)
add_test(NAME plot_sysid_py
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider scripts/tests/test_plot_sysid.py
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(plot_sysid_py PROPERTIES LABELS unit)

# README.md and docs/*.md: every relative link, image and anchor resolves
# (scripts/tests/test_docs_links.py)
add_test(NAME docs_links_py
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider scripts/tests/test_docs_links.py
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_links_py PROPERTIES LABELS unit)

# the README's first Python example (in process) and its first C++ example with its CMakeLists,
# as written; the C++ one built against this build installed into a fresh prefix
# (scripts/tests/test_readme_examples.py; the LCM Python example runs in the network-namespace
# stage, scripts/tests.d/40-net.sh)
add_test(NAME readme_examples_py
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider scripts/tests/test_readme_examples.py
    -k "cpp_example or first_python_example"
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(readme_examples_py PROPERTIES
  LABELS package TIMEOUT 300 ENVIRONMENT "ARMENV_BUILD_DIR=${PROJECT_BINARY_DIR}")

# the subfolders come last: they use every helper defined above
foreach(area base mjcf env tools scripts fuzz bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
