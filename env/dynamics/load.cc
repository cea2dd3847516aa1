#include "env/dynamics/load.h"

#include <string>

#include "mjcf/model/spec.h"
#include "mjcf/model/urdf_writer.h"

namespace armenv::dynamics {

namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

Model LoadModel(const std::string& path) {
  if (EndsWith(path, ".yaml") || EndsWith(path, ".yml")) {
    const model::RobotSpec spec = model::LoadSpecFile(path);
    model::UrdfOptions options;
    options.source_name = path;
    Model m = ModelFromUrdfString(model::SpecToUrdf(spec, options), path + " (as URDF)");
    m.gravity = spec.gravity;
    return m;
  }
  return ModelFromUrdfFile(path);
}

}  // namespace armenv::dynamics
