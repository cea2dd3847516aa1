# LCM message types: one .lcm file per type. lcm-gen runs at build time for C++ (headers in
# build/lcm_types/cpp) and Python (modules in build/python); generated code is never committed.
set(ARMENV_LCM_TYPES
  announce_t.lcm
  batch_reply_t.lcm
  image_reply_t.lcm
  image_request_t.lcm
  joint_state_t.lcm
  observe_request_t.lcm
  reset_request_t.lcm
  spec_reply_t.lcm
  spec_reply_v5_t.lcm
  spec_request_t.lcm
  status_reply_t.lcm
  status_request_t.lcm
  step_request_t.lcm
)
set(LCM_CPP_DIR ${CMAKE_CURRENT_BINARY_DIR}/cpp)
set(LCM_PY_DIR ${PROJECT_BINARY_DIR}/python)
set(ARMENV_LCM_PYTHON_DIR ${LCM_PY_DIR} PARENT_SCOPE)

# one lcm-gen call per language over every file: lcm-gen -p rewrites the package's __init__.py,
# so parallel per-file calls would race on it
set(lcm_outputs)
set(lcm_inputs)
foreach(type_file ${ARMENV_LCM_TYPES})
  get_filename_component(type_name ${type_file} NAME_WE)
  # every type lives in package armenv_msgs
  list(APPEND lcm_outputs ${LCM_CPP_DIR}/armenv_msgs/${type_name}.hpp
                          ${LCM_PY_DIR}/armenv_msgs/${type_name}.py)
  list(APPEND lcm_inputs ${CMAKE_CURRENT_SOURCE_DIR}/${type_file})
endforeach()
add_custom_command(
  OUTPUT ${lcm_outputs}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${LCM_PY_DIR}/armenv_msgs
  COMMAND ${CMAKE_COMMAND} -E make_directory ${LCM_CPP_DIR} ${LCM_PY_DIR}
  COMMAND ${LCM_GEN} --cpp --cpp-hpath ${LCM_CPP_DIR} ${lcm_inputs}
  COMMAND ${LCM_GEN} --python --ppath ${LCM_PY_DIR} ${lcm_inputs}
  DEPENDS ${lcm_inputs}
  COMMENT "lcm-gen armenv_msgs (${CMAKE_CURRENT_SOURCE_DIR})"
  VERBATIM)
# the raw-bytes validator's schemas (env/net/wire.h), generated from the same files
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(ARMENV_LCM_SCHEMA_GEN ${CMAKE_CURRENT_SOURCE_DIR}/lcm_schema_gen.py
    CACHE INTERNAL "lcm_types/lcm_schema_gen.py")
add_custom_command(
  OUTPUT ${LCM_CPP_DIR}/armenv_msgs/wire_schemas.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${LCM_CPP_DIR}/armenv_msgs
  COMMAND ${Python3_EXECUTABLE} ${ARMENV_LCM_SCHEMA_GEN} ${LCM_CPP_DIR}/armenv_msgs/wire_schemas.h
          ${lcm_inputs}
  DEPENDS ${lcm_inputs} ${ARMENV_LCM_SCHEMA_GEN}
  COMMENT "lcm_schema_gen armenv_msgs/wire_schemas.h"
  VERBATIM)
add_custom_target(armenv_lcm_gen DEPENDS ${lcm_outputs} ${LCM_CPP_DIR}/armenv_msgs/wire_schemas.h)

# header-only target carrying the generated C++ types and liblcm (SYSTEM: generated code is
# not held to our warning flags); installed into PREFIX/include/armenv/armenv_msgs
add_library(armenv_lcm_types INTERFACE)
add_dependencies(armenv_lcm_types armenv_lcm_gen)
target_include_directories(armenv_lcm_types SYSTEM INTERFACE
  $<BUILD_INTERFACE:${LCM_CPP_DIR}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/armenv>)
target_link_libraries(armenv_lcm_types INTERFACE PkgConfig::LCM)

# Java classes of the types and a jar (build/lcm_types/armenv_msgs.jar) for lcm-spy
# (scripts/lcm-spy.sh), only when a JDK and LCM's lcm.jar (Debian: liblcm-java) are present; the
# build never needs Java
find_package(Java COMPONENTS Development QUIET)
find_file(ARMENV_LCM_JAR lcm.jar PATHS /usr/share/java /usr/local/share/java NO_DEFAULT_PATH)
if(Java_JAVAC_EXECUTABLE AND Java_JAR_EXECUTABLE AND ARMENV_LCM_JAR)
  set(LCM_JAVA_DIR ${CMAKE_CURRENT_BINARY_DIR}/java)
  set(ARMENV_MSGS_JAR ${CMAKE_CURRENT_BINARY_DIR}/armenv_msgs.jar)
  set(java_sources)
  foreach(type_file ${ARMENV_LCM_TYPES})
    get_filename_component(type_name ${type_file} NAME_WE)
    list(APPEND java_sources ${LCM_JAVA_DIR}/armenv_msgs/${type_name}.java)
  endforeach()
  add_custom_command(
    OUTPUT ${ARMENV_MSGS_JAR}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${LCM_JAVA_DIR}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${LCM_JAVA_DIR}/classes
    COMMAND ${LCM_GEN} --java --jpath ${LCM_JAVA_DIR} ${lcm_inputs}
    COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${ARMENV_LCM_JAR} -d ${LCM_JAVA_DIR}/classes
            ${java_sources}
    COMMAND ${Java_JAR_EXECUTABLE} cf ${ARMENV_MSGS_JAR} -C ${LCM_JAVA_DIR}/classes .
    DEPENDS ${lcm_inputs}
    COMMENT "lcm-gen --java armenv_msgs and armenv_msgs.jar"
    VERBATIM)
  add_custom_target(armenv_lcm_java ALL DEPENDS ${ARMENV_MSGS_JAR})
  message(STATUS "armenv: Java classes of the LCM types (armenv_msgs.jar, for lcm-spy)")
else()
  message(STATUS "armenv: no JDK or lcm.jar (liblcm-java): armenv_msgs.jar not built")
endif()
