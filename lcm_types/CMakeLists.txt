# LCM message types: one .lcm file per type. lcm-gen runs at build time for C++ (headers in
# build/lcm_types/cpp) and Python (modules in build/python); generated code is never committed.
set(ARMENV_LCM_TYPES
  # list the .lcm files here, one type per file
)
set(LCM_CPP_DIR ${CMAKE_CURRENT_BINARY_DIR}/cpp)
set(LCM_PY_DIR ${PROJECT_BINARY_DIR}/python)
set(ARMENV_LCM_PYTHON_DIR ${LCM_PY_DIR} PARENT_SCOPE)

set(lcm_outputs)
foreach(type_file ${ARMENV_LCM_TYPES})
  get_filename_component(type_name ${type_file} NAME_WE)
  # every type lives in package armenv_msgs
  set(cpp_out ${LCM_CPP_DIR}/armenv_msgs/${type_name}.hpp)
  set(py_out ${LCM_PY_DIR}/armenv_msgs/${type_name}.py)
  add_custom_command(
    OUTPUT ${cpp_out} ${py_out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${LCM_CPP_DIR} ${LCM_PY_DIR}
    COMMAND ${LCM_GEN} --cpp --cpp-hpath ${LCM_CPP_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${type_file}
    COMMAND ${LCM_GEN} --python --ppath ${LCM_PY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${type_file}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${type_file}
    COMMENT "lcm-gen ${type_file}"
    VERBATIM)
  list(APPEND lcm_outputs ${cpp_out} ${py_out})
endforeach()
add_custom_target(armenv_lcm_gen DEPENDS ${lcm_outputs})

# header-only target carrying the generated C++ types and liblcm
add_library(armenv_lcm_types INTERFACE)
add_dependencies(armenv_lcm_types armenv_lcm_gen)
target_include_directories(armenv_lcm_types INTERFACE ${LCM_CPP_DIR})
target_link_libraries(armenv_lcm_types INTERFACE PkgConfig::LCM)
