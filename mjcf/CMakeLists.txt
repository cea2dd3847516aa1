# description layer: robot spec -> URDF (model/), URDF -> MJCF (convert/)
# each area is its own library in its own subfolder.
add_library(armenv_textio STATIC input_file.cc text_io.cc)
target_include_directories(armenv_textio PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(armenv_textio PRIVATE armenv_warnings)

foreach(area controllers model convert)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
