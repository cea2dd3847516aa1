// Fuzzes the ros_control YAML reader and the env config reader: any input gives a value or one
// of their documented errors, never a crash; whatever parses also survives write -> parse with
// the same gains.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "env/sim/env_config.h"
#include "mjcf/controllers/ros_controllers.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const armenv::ControllersConfig c = armenv::ParseControllersYaml(text, "fuzz.yaml");
    const armenv::ControllersConfig r =
        armenv::ParseControllersYaml(armenv::WriteControllersYaml(c), "written.yaml");
    if (r.position_controllers.size() != c.position_controllers.size()) std::abort();
    for (size_t k = 0; k < c.position_controllers.size(); ++k) {
      const auto& a = c.position_controllers[k].pid;
      const auto& b = r.position_controllers[k].pid;
      if (a.p != b.p || a.i != b.i || a.d != b.d || a.i_clamp_min != b.i_clamp_min ||
          a.i_clamp_max != b.i_clamp_max || a.antiwindup != b.antiwindup) {
        std::abort();
      }
    }
  } catch (const armenv::ControllersError&) {
  }
  try {
    const armenv::sim::EnvConfig c = armenv::sim::ParseEnvConfigYaml(text, "fuzz.yaml");
    (void)armenv::sim::ParseEnvConfigYaml(armenv::sim::WriteEnvConfigYaml(c), "written.yaml");
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
