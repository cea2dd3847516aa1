# headless rendering: MuJoCo's mjr_* renderer offscreen through EGL (surfaceless Mesa/llvmpipe),
# PNG files through libpng, videos through an ffmpeg child process.
#
# libEGL is loaded at run time (dlopen), so every armenv binary starts on a machine without EGL
# and only rendering reports what to install. The EGL headers (libegl-dev) and libpng are needed
# to build (found in the top-level CMakeLists.txt): without them this part is left out.
#
# The camera (camera.h) is an adapter over a model's `const mjData*`: env/sim knows nothing of
# rendering and links none of this; the server's backend and the rollouts hand it their states.
if(NOT ARMENV_HAVE_RENDER)
  return()
endif()

add_library(armenv_render STATIC
  camera.cc
  image.cc
  egl_context.cc
  framing.cc
  renderer.cc
  video.cc
  recorder.cc
)
target_include_directories(armenv_render PUBLIC ${ARMENV_INCLUDES})
target_include_directories(armenv_render SYSTEM PRIVATE ${ARMENV_EGL_INCLUDE_DIR})
target_link_libraries(armenv_render
  PUBLIC armenv_core
  PRIVATE armenv_textio PNG::PNG ${CMAKE_DL_LIBS} Threads::Threads armenv_warnings)
