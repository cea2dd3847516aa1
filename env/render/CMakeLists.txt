# headless rendering: MuJoCo's mjr_* renderer offscreen through EGL (surfaceless Mesa/llvmpipe),
# PNG files through libpng, videos through an ffmpeg child process.
#
# libEGL is loaded at run time (dlopen), so every armenv binary starts on a machine without EGL
# and only rendering reports what to install. The EGL headers (libegl-dev) are needed to build.
find_package(PNG REQUIRED)
find_path(ARMENV_EGL_INCLUDE_DIR EGL/egl.h)
if(NOT ARMENV_EGL_INCLUDE_DIR)
  message(FATAL_ERROR "EGL headers not found: install libegl-dev (scripts/install_deps.sh)")
endif()

add_library(armenv_render STATIC
  image.cc
  egl_context.cc
  framing.cc
  renderer.cc
  video.cc
  recorder.cc
)
target_include_directories(armenv_render PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(armenv_render SYSTEM PRIVATE ${ARMENV_EGL_INCLUDE_DIR})
target_link_libraries(armenv_render
  PUBLIC armenv_core
  PRIVATE armenv_textio PNG::PNG ${CMAKE_DL_LIBS} Threads::Threads armenv_warnings)
