# armenv: MuJoCo-backed RL environment server for manipulator arms.
cmake_minimum_required(VERSION 3.22)
project(armenv VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "build type" FORCE)
endif()

option(ARMENV_WERROR "treat warnings as errors (on in CI)" OFF)
option(ARMENV_SANITIZE "build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(ARMENV_BUILD_TESTS "build the GoogleTest suite" ON)
option(ARMENV_BUILD_BENCHMARKS "build the Google Benchmark programs" ON)
option(ARMENV_BUILD_FUZZERS "build libFuzzer targets (needs clang)" OFF)

# every binary lands in build/bin
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# warnings, applied to our own targets through armenv_warnings
add_library(armenv_warnings INTERFACE)
target_compile_options(armenv_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
if(ARMENV_WERROR)
  target_compile_options(armenv_warnings INTERFACE -Werror)
endif()
if(ARMENV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# dependencies: every one is a Debian package (see README, scripts/install_deps.sh)
find_package(Threads REQUIRED)
find_package(mujoco 2.2 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
# request authentication (HMAC-SHA256): libcrypto of libssl-dev
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_program(LCM_GEN lcm-gen REQUIRED)

# urdfdom 3.0.1 exports variables, not targets: wrap them once
add_library(armenv_urdfdom INTERFACE)
target_include_directories(armenv_urdfdom SYSTEM INTERFACE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(armenv_urdfdom INTERFACE ${urdfdom_LIBRARIES})

# libraries from the ground floor up (base, description, simulation), messages, tools, tests;
# README "Layout" has the picture and tests/layers_test.py enforces it
add_subdirectory(base)
add_subdirectory(lcm_types)
add_subdirectory(mjcf)
add_subdirectory(env)
add_subdirectory(tools)

if(ARMENV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
