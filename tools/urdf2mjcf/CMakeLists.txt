# urdf2mjcf: the converter's command line (flags and printing only; the work is armenv_convert)
add_executable(urdf2mjcf main.cc)
target_link_libraries(urdf2mjcf PRIVATE armenv_convert armenv_cli armenv_core armenv_warnings)
target_compile_definitions(urdf2mjcf PRIVATE ARMENV_VERSION="${PROJECT_VERSION}")
