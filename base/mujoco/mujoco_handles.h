// RAII ownership of MuJoCo objects and the process-wide MuJoCo set-up.
//
// Every mjModel/mjData in armenv is held by one of these handles; every load is checked and
// MuJoCo's own error text ends up in the exception.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace armenv {

// thrown when MuJoCo reports a fatal error (mju_error) or a model fails to load/compile
class MujocoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// () => MuJoCo ready for use in this process. Idempotent and thread-safe.
// Checks mj_version() against the header the code was built with (throws MujocoError on a
// mismatch) and installs handlers: mju_error throws MujocoError instead of MuJoCo 2.2's default,
// which waits on stdin; mju_warning goes to stderr unless ARMENV_QUIET_MUJOCO is set. Turns on
// the collision prefilter (collision_prefilter.h: same contacts, fewer narrow-phase calls).
void InitMujoco();

// (path to MJCF or URDF) => compiled model. Throws MujocoError naming the file and quoting
// MuJoCo's message. Never hand untrusted URDF to this: MuJoCo 2.2.2's URDF importer crashes on
// some inputs (use the converter in mjcf/convert instead).
[[nodiscard]] ModelPtr LoadModelFile(const std::string& path);

// (MJCF text) => compiled model, through MuJoCo's virtual file system so nothing touches disk.
// `virtual_name` is the file name MuJoCo reports in errors. Throws MujocoError.
[[nodiscard]] ModelPtr LoadModelString(const std::string& xml,
                                       const std::string& virtual_name = "model.xml");

// (model) => fresh data for it. Throws MujocoError when MuJoCo cannot allocate it.
[[nodiscard]] DataPtr MakeData(const mjModel* m);

}  // namespace armenv
