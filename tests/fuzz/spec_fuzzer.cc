// Fuzzes the robot spec reader: any input gives a spec or one SpecError, never a crash or another
// exception; whatever parses also goes through the URDF writer and the table checks.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "mjcf/model/spec.h"
#include "mjcf/model/table.h"
#include "mjcf/model/urdf_writer.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  armenv::model::RobotSpec spec;
  try {
    spec = armenv::model::ParseSpec(text, "fuzz.yaml");
  } catch (const armenv::model::SpecError&) {
    return 0;
  }
  // a valid spec must be usable everywhere without throwing
  const std::string urdf = armenv::model::SpecToUrdf(spec);
  if (urdf.find("<robot") == std::string::npos) std::abort();
  (void)armenv::model::LinkInertiaTable(spec);
  (void)armenv::model::CheckReferences(spec);
  (void)armenv::model::WorstGravityLoads(spec, 4);
  return 0;
}
