# A project outside armenv that uses the installed package, as README "Installing and linking
# armenv" shows: scripts/tests/package_test.sh installs the build into a temporary prefix and
# builds this against it (-DCMAKE_PREFIX_PATH=PREFIX).
cmake_minimum_required(VERSION 3.22)
project(armenv_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(armenv 0.1 REQUIRED COMPONENTS sim model net)

# the public headers compile on their own and cleanly under strict warnings
add_executable(armenv_consumer main.cc headers.cc)
target_link_libraries(armenv_consumer PRIVATE armenv::sim armenv::model armenv::net)
target_compile_options(armenv_consumer PRIVATE -Wall -Wextra -Wpedantic -Werror)

# (target) => every target in its link closure (link-only dependencies included)
function(armenv_link_closure target out)
  set(seen "")
  set(todo ${target})
  while(todo)
    list(POP_FRONT todo t)
    if(NOT TARGET ${t} OR t IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${t})
    get_target_property(deps ${t} INTERFACE_LINK_LIBRARIES)
    foreach(d IN LISTS deps)
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" d "${d}")
      list(APPEND todo ${d})
    endforeach()
  endwhile()
  set(${out} ${seen} PARENT_SCOPE)
endfunction()

# rendering sits beside the simulation: armenv::sim links neither armenv::render nor libpng
armenv_link_closure(armenv::sim sim_closure)
foreach(forbidden armenv::render PNG::PNG)
  if(forbidden IN_LIST sim_closure)
    message(FATAL_ERROR "armenv::sim links ${forbidden} (closure: ${sim_closure})")
  endif()
endforeach()
# and the protocol needs no MuJoCo
armenv_link_closure(armenv::net net_closure)
if(mujoco::mujoco IN_LIST net_closure)
  message(FATAL_ERROR "armenv::net links MuJoCo (closure: ${net_closure})")
endif()
message(STATUS "armenv ${armenv_VERSION}: libraries ${armenv_LIBRARIES}")
