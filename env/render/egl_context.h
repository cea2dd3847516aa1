// An OpenGL context without any window or display server: EGL on Mesa's surfaceless platform
// (llvmpipe, software rendering), made current with EGL_NO_SURFACE. MuJoCo renders into its own
// offscreen framebuffer object inside it.
//
// libEGL.so.1 is loaded at run time the first time a context is asked for, so a machine without
// EGL runs everything else; the environment variable ARMENV_EGL_LIBRARY names another library
// file to load instead (tests use it to check the "missing EGL" message).
#pragma once

#include <memory>
#include <string>

#include "env/render/status.h"

namespace armenv::render {

// the Debian packages headless rendering needs, for error messages
inline constexpr char kEglPackages[] = "libegl1 libegl-mesa0 libgl1-mesa-dri";

class EglContext {
 public:
  // () => a new context on the process-wide EGL display, not current on any thread. The display
  // is opened once per process (surfaceless Mesa platform, else the default display). Errors say
  // what to install when libEGL or a driver is missing.
  [[nodiscard]] static Status Create(std::unique_ptr<EglContext>* out);

  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  // () => this context current on the calling thread (GL calls may follow). A context can be
  // current on one thread at a time: callers serialise use of one context.
  [[nodiscard]] Status MakeCurrent();
  // () => no context current on the calling thread
  void Release();

  // (GL function name) => its address in the current driver, or nullptr
  void* GetProcAddress(const char* name) const;

  // "vendor / version" of the EGL display, for logs
  static std::string Describe();

 private:
  EglContext() = default;
  void* context_ = nullptr;  // EGLContext
};

}  // namespace armenv::render
