# `import armenv`: the in-process batch for Python (pybind11 over net::SimBackend) and the LCM
# client and pool (net::Client, net::Pool; net_module.cc). Built into build/python (where
# armenv_client finds it) and installed where
# Debian's python3 looks: PREFIX/lib/python3/dist-packages under /usr, else
# PREFIX/lib/python3.X/dist-packages (/usr/local's is on Debian's sys.path; another prefix
# needs PYTHONPATH). ARMENV_PYTHON_INSTALL_DIR overrides it (relative: to the prefix).
pybind11_add_module(armenv_python MODULE armenv_module.cc net_module.cc)
set_target_properties(armenv_python PROPERTIES
  OUTPUT_NAME armenv
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_include_directories(armenv_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(armenv_python PRIVATE armenv_net_sim armenv_net armenv_sim armenv_warnings)

if(NOT ARMENV_PYTHON_INSTALL_DIR)
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(ARMENV_PYTHON_INSTALL_DIR "lib/python3/dist-packages")
  else()
    set(ARMENV_PYTHON_INSTALL_DIR
        "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages")
  endif()
endif()
install(TARGETS armenv_python LIBRARY DESTINATION ${ARMENV_PYTHON_INSTALL_DIR})
