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

# dependencies: every one is a Debian package (see docs/install.md, scripts/install_deps.sh). The core
# (base, mjcf, env/dynamics, env/sim, env/tune) needs the first group; each optional part is built
# only where its own dependencies are found (docs/install.md "Installing and linking armenv")
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
find_package(Threads REQUIRED)
find_package(mujoco 2.2 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(console_bridge REQUIRED)
find_package(PkgConfig REQUIRED)
# render: EGL headers (libEGL itself is loaded at run time) and libpng
find_package(PNG QUIET)
find_path(ARMENV_EGL_INCLUDE_DIR EGL/egl.h)
# rollout (HDF5 datasets, JSON attributes; with render for the camera images)
find_package(nlohmann_json 3 QUIET)
find_package(HDF5 QUIET COMPONENTS C)
# net: LCM and lcm-gen; request authentication (HMAC-SHA256) through libcrypto of libssl-dev
find_package(OpenSSL QUIET COMPONENTS Crypto)
pkg_check_modules(LCM QUIET IMPORTED_TARGET lcm)
find_program(LCM_GEN lcm-gen)
# python: `import armenv` (tools/python) through Debian's pybind11 for Debian's /usr/bin/python3
# (the first python3 on PATH may be another interpreter); ARMENV_PYTHON picks another
set(ARMENV_PYTHON "/usr/bin/python3" CACHE FILEPATH "the Python the armenv module is built for")
if(EXISTS "${ARMENV_PYTHON}")
  set(Python_EXECUTABLE "${ARMENV_PYTHON}")
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()

set(ARMENV_HAVE_RENDER OFF)
if(PNG_FOUND AND ARMENV_EGL_INCLUDE_DIR)
  set(ARMENV_HAVE_RENDER ON)
endif()
set(ARMENV_HAVE_ROLLOUT OFF)
if(ARMENV_HAVE_RENDER AND nlohmann_json_FOUND AND HDF5_FOUND)
  set(ARMENV_HAVE_ROLLOUT ON)
endif()
set(ARMENV_HAVE_NET OFF)
if(LCM_FOUND AND LCM_GEN AND OpenSSL_FOUND)
  set(ARMENV_HAVE_NET ON)
endif()
# the libraries built, as armenv::NAME (cmake/armenvConfig.cmake.in finds what each one needs)
set(ARMENV_LIBRARIES base textio yaml kinematics core vocab urdf_log controllers model convert dynamics
  dynamics_urdf dynamics_load sim tune)
set(ARMENV_MISSING "")
if(ARMENV_HAVE_RENDER)
  list(APPEND ARMENV_LIBRARIES render)
else()
  list(APPEND ARMENV_MISSING "render (libegl-dev, libpng-dev)")
endif()
if(ARMENV_HAVE_ROLLOUT)
  list(APPEND ARMENV_LIBRARIES rollout)
else()
  list(APPEND ARMENV_MISSING "rollout (render, libhdf5-dev, nlohmann-json3-dev)")
endif()
if(ARMENV_HAVE_NET)
  list(APPEND ARMENV_LIBRARIES lcm_types net)
else()
  list(APPEND ARMENV_MISSING "net (liblcm-dev, liblcm-bin, libssl-dev)")
endif()
if(ARMENV_HAVE_NET AND ARMENV_HAVE_RENDER)
  list(APPEND ARMENV_LIBRARIES net_sim)
endif()
# the Python module needs the server's backend (net and render) and pybind11
set(ARMENV_CAN_PYTHON OFF)
if(pybind11_FOUND AND ARMENV_HAVE_NET AND ARMENV_HAVE_RENDER)
  set(ARMENV_CAN_PYTHON ON)
endif()
option(ARMENV_BUILD_PYTHON "build the Python module armenv (pybind11-dev, python3-dev)"
  ${ARMENV_CAN_PYTHON})
if(ARMENV_BUILD_PYTHON AND NOT ARMENV_CAN_PYTHON)
  message(FATAL_ERROR "ARMENV_BUILD_PYTHON needs pybind11-dev and python3-dev (found: "
                      "${pybind11_FOUND}), and the net and render parts")
endif()
if(NOT ARMENV_BUILD_PYTHON)
  message(STATUS "armenv: not building the Python module armenv (pybind11-dev, python3-dev)")
endif()
if(ARMENV_MISSING)
  string(JOIN ", " armenv_missing_text ${ARMENV_MISSING})
  message(STATUS "armenv: not building ${armenv_missing_text}; the armenv command and the tests "
                 "need every part (scripts/install_deps.sh installs them)")
endif()

# include directories of every library: the source tree while building; once installed,
# PREFIX/include/armenv (the folders, as in this tree) and PREFIX/include (<armenv/NAME.h>)
set(ARMENV_INCLUDES
  "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>"
  "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>"
  "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/armenv>"
  "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")

# urdfdom 3.0.1 exports variables, not targets: wrap them once
add_library(armenv_urdfdom INTERFACE)
target_include_directories(armenv_urdfdom SYSTEM INTERFACE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(armenv_urdfdom INTERFACE ${urdfdom_LIBRARIES})

# libraries from the ground floor up (base, description, simulation), messages, tools, tests;
# docs/layout.md "Layers" has the picture and tests/layers_test.py enforces it
add_subdirectory(base)
if(ARMENV_HAVE_NET)
  add_subdirectory(lcm_types)
endif()
add_subdirectory(mjcf)
add_subdirectory(env)
add_subdirectory(tools)

# the installed package: libraries, headers, armenvConfig.cmake (docs/install.md "Installing and linking")
include(cmake/install.cmake)

if(ARMENV_BUILD_TESTS AND ARMENV_MISSING)
  message(STATUS "armenv: tests skipped: they need every part")
elseif(ARMENV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
