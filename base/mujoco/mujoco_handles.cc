#include "base/mujoco/mujoco_handles.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

#include "base/io/input_file.h"
#include "base/mujoco/collision_prefilter.h"

namespace armenv {

namespace {

// mju_error handler: MuJoCo is compiled with unwind tables on Debian amd64, so throwing from
// here unwinds back to the caller of the engine function.
void ThrowingErrorHandler(const char* msg) { throw MujocoError(std::string("MuJoCo: ") + msg); }

void WarningHandler(const char* msg) {
  static const bool quiet = std::getenv("ARMENV_QUIET_MUJOCO") != nullptr;
  if (!quiet) std::fprintf(stderr, "MuJoCo warning: %s\n", msg);
}

}  // namespace

void InitMujoco() {
  static std::once_flag once;
  std::call_once(once, [] {
    // the library must be the version we compiled against
    if (mj_version() != mjVERSION_HEADER) {
      throw MujocoError("MuJoCo library version " + std::to_string(mj_version()) +
                        " does not match header version " + std::to_string(mjVERSION_HEADER));
    }
    mju_user_error = ThrowingErrorHandler;
    mju_user_warning = WarningHandler;
    // exact bounding-box test before MuJoCo's convex narrow phase (collision_prefilter.h)
    SetCollisionPrefilter(true);
  });
}

ModelPtr LoadModelFile(const std::string& path) {
  InitMujoco();
  // MuJoCo opens the file itself: refuse devices, FIFOs and huge files before it does
  if (std::string e = CheckInputFile(path); !e.empty()) {
    throw MujocoError(path + ": MuJoCo could not load the model: " + e);
  }
  char error[1024] = "";
  mjModel* m = mj_loadXML(path.c_str(), nullptr, error, sizeof(error));
  if (!m) {
    throw MujocoError(path +
                      ": MuJoCo could not load the model: " + (error[0] ? error : "unknown error"));
  }
  return ModelPtr(m);
}

ModelPtr LoadModelString(const std::string& xml, const std::string& virtual_name) {
  InitMujoco();
  // the VFS is large (it holds fixed arrays); keep it off the stack
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  int rc = mj_makeEmptyFileVFS(vfs.get(), virtual_name.c_str(), static_cast<int>(xml.size()));
  if (rc != 0) {
    mj_deleteVFS(vfs.get());
    throw MujocoError(virtual_name + ": could not create a MuJoCo virtual file (code " +
                      std::to_string(rc) + ")");
  }
  int index = mj_findFileVFS(vfs.get(), virtual_name.c_str());
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1024] = "";
  mjModel* m = mj_loadXML(virtual_name.c_str(), vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (!m) {
    throw MujocoError(virtual_name +
                      ": MuJoCo could not load the model: " + (error[0] ? error : "unknown error"));
  }
  return ModelPtr(m);
}

DataPtr MakeData(const mjModel* m) {
  InitMujoco();
  mjData* d = mj_makeData(m);
  if (!d) throw MujocoError("MuJoCo could not allocate mjData");
  return DataPtr(d);
}

}  // namespace armenv
