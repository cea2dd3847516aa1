# description layer: robot spec -> URDF (model/), URDF -> MJCF (convert/), ros_control gains
# (controllers/); built on base/ only. each area is its own library in its own subfolder.
foreach(area controllers model convert)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
