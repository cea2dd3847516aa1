# The installed package (included by the top-level CMakeLists.txt after every library is made):
#
#   cmake --install build --prefix PREFIX
#
# puts the static libraries in PREFIX/lib, the headers in PREFIX/include/armenv (the source
# folders as they are, the generated LCM types in armenv_msgs/) with one public header per
# library in PREFIX/include/armenv/NAME.h, the commands in PREFIX/bin, the paper arm in
# PREFIX/share/armenv/models, and the CMake package in PREFIX/lib/cmake/armenv, so that
#
#   find_package(armenv 0.1 REQUIRED [COMPONENTS render net ...])
#   target_link_libraries(app PRIVATE armenv::sim)
#
# works; armenvConfig.cmake finds the dependencies of the libraries that were built.

# armenv::NAME for every library, also inside this build (add_subdirectory users, tests)
foreach(name ${ARMENV_LIBRARIES})
  set_target_properties(armenv_${name} PROPERTIES EXPORT_NAME ${name})
  add_library(armenv::${name} ALIAS armenv_${name})
endforeach()
# referenced by the libraries' link interfaces (as link-only or interface dependencies), so they
# are exported too
set_target_properties(armenv_warnings PROPERTIES EXPORT_NAME warnings)
set_target_properties(armenv_urdfdom PROPERTIES EXPORT_NAME urdfdom)

set(armenv_install_targets armenv_warnings armenv_urdfdom)
foreach(name ${ARMENV_LIBRARIES})
  list(APPEND armenv_install_targets armenv_${name})
endforeach()
install(TARGETS ${armenv_install_targets}
  EXPORT armenvTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT armenvTargets
  NAMESPACE armenv::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/armenv)

# headers: the folders of the libraries built (tools/ is not a library), and the public ones
# (env/sysid, the identification behind `armenv sysid`, is not an installed library yet)
# (env/sim/dataset holds the dataset writer's internal headers, which include <hdf5.h>)
set(armenv_header_excludes PATTERN models EXCLUDE PATTERN sysid EXCLUDE PATTERN dataset EXCLUDE)
set(armenv_public_excludes)
foreach(part render rollout net net_sim)
  if(NOT part IN_LIST ARMENV_LIBRARIES)
    list(APPEND armenv_public_excludes PATTERN ${part}.h EXCLUDE)
  endif()
endforeach()
if(NOT render IN_LIST ARMENV_LIBRARIES)
  list(APPEND armenv_header_excludes PATTERN render EXCLUDE)
endif()
if(NOT net IN_LIST ARMENV_LIBRARIES)
  list(APPEND armenv_header_excludes PATTERN net EXCLUDE)
endif()
install(DIRECTORY base mjcf env
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/armenv
  FILES_MATCHING PATTERN "*.h" ${armenv_header_excludes})
install(DIRECTORY include/armenv
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.h" ${armenv_public_excludes})
if(net IN_LIST ARMENV_LIBRARIES)
  install(DIRECTORY ${PROJECT_BINARY_DIR}/lcm_types/cpp/armenv_msgs
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/armenv)
endif()
install(FILES mjcf/models/paper_arm5.xml mjcf/models/paper_arm5.urdf mjcf/models/paper_arm5.yaml
              mjcf/models/paper_arm5_controllers.yaml
  DESTINATION ${CMAKE_INSTALL_DATADIR}/armenv/models)

# the package files
set(ARMENV_INSTALLED_LIBRARIES ${ARMENV_LIBRARIES})
configure_package_config_file(cmake/armenvConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cmake/armenvConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/armenv)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/armenvConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/armenvConfig.cmake
              ${PROJECT_BINARY_DIR}/cmake/armenvConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/armenv)
