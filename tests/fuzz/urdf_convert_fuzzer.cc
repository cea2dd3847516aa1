// libFuzzer target: URDF text -> urdfdom parse -> IR -> MJCF -> MuJoCo compile and a few steps.
// Bad input must end as a ConvertError (or MuJoCo refusing the model); anything else that
// escapes, and any crash, sanitizer report or hang, is a bug. The first byte picks the options.
#include <cstddef>
#include <cstdint>
#include <string>

#include "base/mujoco/mujoco_handles.h"
#include "mjcf/convert/convert.h"

namespace {

// steps run on every model that compiles
constexpr int kSteps = 10;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  armenv::InitMujoco();
  // options from the first byte, so every policy is exercised
  const uint8_t flags = data[0];
  armenv::convert::ConvertOptions options;
  options.fuse_fixed = flags & 1;
  options.inertia_from_geometry = flags & 2;
  options.discard_visuals = flags & 4;
  options.exclude_adjacent_contacts = flags & 8;
  options.floating_base = flags & 16;
  options.actuators = (flags & 32) ? armenv::convert::ActuatorPolicy::kPosition
                                   : armenv::convert::ActuatorPolicy::kMotor;
  options.name_prefix = (flags & 64) ? "p_" : "";
  options.use_ros_package_path = false;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  std::string mjcf;
  try {
    mjcf = armenv::convert::ConvertUrdfString(text, "fuzz.urdf", "/nonexistent-fuzz-dir", options)
               .mjcf;
  } catch (const armenv::convert::ConvertError&) {
    return 0;
  }
  try {
    armenv::ModelPtr m = armenv::LoadModelString(mjcf);
    armenv::DataPtr d = armenv::MakeData(m.get());
    for (int i = 0; i < kSteps; ++i) mj_step(m.get(), d.get());
  } catch (const armenv::MujocoError&) {
  }
  return 0;
}
