#include "env/render/egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <dlfcn.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

namespace armenv::render {

namespace {

// the EGL entry points we use, resolved from the library loaded at run time
struct EglApi {
  PFNEGLGETPROCADDRESSPROC GetProcAddress = nullptr;
  PFNEGLGETDISPLAYPROC GetDisplay = nullptr;
  PFNEGLINITIALIZEPROC Initialize = nullptr;
  PFNEGLQUERYSTRINGPROC QueryString = nullptr;
  PFNEGLCHOOSECONFIGPROC ChooseConfig = nullptr;
  PFNEGLBINDAPIPROC BindAPI = nullptr;
  PFNEGLCREATECONTEXTPROC CreateContext = nullptr;
  PFNEGLDESTROYCONTEXTPROC DestroyContext = nullptr;
  PFNEGLMAKECURRENTPROC MakeCurrent = nullptr;
  PFNEGLGETERRORPROC GetError = nullptr;
  PFNEGLGETPLATFORMDISPLAYEXTPROC GetPlatformDisplayEXT = nullptr;  // optional extension
};

// the process-wide display: opened once, kept for the life of the process (eglTerminate would
// pull it from under every other context)
struct EglDisplay {
  EglApi api;
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLConfig config = nullptr;
  bool has_config = false;
  std::string description;
  std::string error;  // non-empty when EGL is unusable in this process
};

std::string Hex(EGLint code) {
  char buf[16];
  std::snprintf(buf, sizeof(buf), "0x%04x", static_cast<unsigned>(code));
  return buf;
}

// (library path) => display opened, or its error filled
void OpenDisplay(EglDisplay* egl) {
  // load libEGL with global symbols: MuJoCo's GL loader finds eglGetProcAddress through them
  const char* env_library = std::getenv("ARMENV_EGL_LIBRARY");
  const std::string library = env_library && *env_library ? env_library : "libEGL.so.1";
  void* handle = dlopen(library.c_str(), RTLD_NOW | RTLD_GLOBAL);
  if (!handle) {
    const char* why = dlerror();
    egl->error = "headless rendering needs EGL, and " + library + " could not be loaded (" +
                 (why ? why : "unknown reason") + "): install the Debian packages " + kEglPackages +
                 " (scripts/install_deps.sh does)";
    return;
  }
  EglApi& api = egl->api;
  bool complete = true;
  auto resolve = [&](auto* fn, const char* name) {
    *fn = reinterpret_cast<std::remove_pointer_t<decltype(fn)>>(dlsym(handle, name));
    complete &= *fn != nullptr;
  };
  resolve(&api.GetProcAddress, "eglGetProcAddress");
  resolve(&api.GetDisplay, "eglGetDisplay");
  resolve(&api.Initialize, "eglInitialize");
  resolve(&api.QueryString, "eglQueryString");
  resolve(&api.ChooseConfig, "eglChooseConfig");
  resolve(&api.BindAPI, "eglBindAPI");
  resolve(&api.CreateContext, "eglCreateContext");
  resolve(&api.DestroyContext, "eglDestroyContext");
  resolve(&api.MakeCurrent, "eglMakeCurrent");
  resolve(&api.GetError, "eglGetError");
  if (!complete) {
    egl->error = library + " is not a complete EGL library: install the Debian packages " +
                 std::string(kEglPackages);
    return;
  }

  // surfaceless Mesa first (no display server, no GPU), else the default display
  const char* client_ext = api.QueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client_ext && std::strstr(client_ext, "EGL_MESA_platform_surfaceless")) {
    api.GetPlatformDisplayEXT = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        api.GetProcAddress("eglGetPlatformDisplayEXT"));
  }
  EGLint major = 0, minor = 0;
  if (api.GetPlatformDisplayEXT) {
    egl->display =
        api.GetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (egl->display != EGL_NO_DISPLAY && !api.Initialize(egl->display, &major, &minor)) {
      egl->display = EGL_NO_DISPLAY;
    }
  }
  if (egl->display == EGL_NO_DISPLAY) {
    egl->display = api.GetDisplay(EGL_DEFAULT_DISPLAY);
    if (egl->display == EGL_NO_DISPLAY || !api.Initialize(egl->display, &major, &minor)) {
      egl->error = "EGL is installed but no display could be initialised (EGL error " +
                   Hex(api.GetError()) +
                   "): install Mesa's EGL driver and llvmpipe, Debian "
                   "packages libegl-mesa0 libgl1-mesa-dri";
      egl->display = EGL_NO_DISPLAY;
      return;
    }
  }

  // desktop OpenGL (MuJoCo 2.2 needs the compatibility profile, the default)
  if (!api.BindAPI(EGL_OPENGL_API)) {
    egl->error = "the EGL display does not offer desktop OpenGL (EGL error " + Hex(api.GetError()) +
                 "): install libgl1-mesa-dri";
    return;
  }
  const EGLint attributes[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLint count = 0;
  egl->has_config =
      api.ChooseConfig(egl->display, attributes, &egl->config, 1, &count) && count > 0;
  const char* vendor = api.QueryString(egl->display, EGL_VENDOR);
  egl->description = std::string(vendor ? vendor : "unknown vendor") + ", EGL " +
                     std::to_string(major) + "." + std::to_string(minor) +
                     (api.GetPlatformDisplayEXT ? ", surfaceless" : ", default display");
}

EglDisplay& Display() {
  static EglDisplay egl;
  static std::once_flag once;
  std::call_once(once, [] { OpenDisplay(&egl); });
  return egl;
}

}  // namespace

Status EglContext::Create(std::unique_ptr<EglContext>* out) {
  EglDisplay& egl = Display();
  if (!egl.error.empty()) return Status::Error(egl.error);
  // eglBindAPI is per thread: bind again on the creating thread
  egl.api.BindAPI(EGL_OPENGL_API);
  EGLConfig config = egl.has_config ? egl.config : static_cast<EGLConfig>(nullptr);
  EGLContext context = egl.api.CreateContext(egl.display, config, EGL_NO_CONTEXT, nullptr);
  if (context == EGL_NO_CONTEXT) {
    return Status::Error("cannot create an OpenGL context (EGL error " + Hex(egl.api.GetError()) +
                         "): install libgl1-mesa-dri");
  }
  out->reset(new EglContext());
  (*out)->context_ = context;
  return Status::Ok();
}

EglContext::~EglContext() {
  EglDisplay& egl = Display();
  if (context_) egl.api.DestroyContext(egl.display, static_cast<EGLContext>(context_));
}

Status EglContext::MakeCurrent() {
  EglDisplay& egl = Display();
  egl.api.BindAPI(EGL_OPENGL_API);
  if (!egl.api.MakeCurrent(egl.display, EGL_NO_SURFACE, EGL_NO_SURFACE,
                           static_cast<EGLContext>(context_))) {
    return Status::Error("cannot make the OpenGL context current (EGL error " +
                         Hex(egl.api.GetError()) + ")");
  }
  return Status::Ok();
}

void EglContext::Release() {
  EglDisplay& egl = Display();
  egl.api.MakeCurrent(egl.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
}

void* EglContext::GetProcAddress(const char* name) const {
  return reinterpret_cast<void*>(Display().api.GetProcAddress(name));
}

std::string EglContext::Describe() {
  EglDisplay& egl = Display();
  return egl.error.empty() ? egl.description : egl.error;
}

}  // namespace armenv::render
