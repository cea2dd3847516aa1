// Loading a dynamics model from a file of either kind the CLI accepts: a robot spec (.yaml/.yml,
// mjcf/model) goes spec -> URDF text -> the urdfdom reader, so both paths share one reader; any
// other file is read as URDF. Kept out of armenv_dynamics so that the core stays Eigen-only.
#pragma once

#include <string>

#include "env/dynamics/urdf_model.h"

namespace armenv::dynamics {

// (path to a spec .yaml/.yml or a URDF) => model; a spec's gravity replaces the default.
// Throws std::runtime_error naming the file (and the spec's or URDF's offending field).
Model LoadModel(const std::string& path);

}  // namespace armenv::dynamics
