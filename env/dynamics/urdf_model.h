// URDF (urdfdom) => dynamics::Model: the one part of the dynamics library that reads files and
// links urdfdom and tinyxml2 (target armenv_dynamics_urdf); the algorithms stay Eigen only.
#pragma once

#include <string>

#include "env/dynamics/model.h"

namespace armenv::dynamics {

// (URDF text, name used in errors) => model. Throws std::runtime_error with one message naming
// the source and the offending link/joint: urdfdom parse errors (its log is captured, never
// printed), floating/planar or mimic joints, zero axes, negative or non-finite masses and
// inertias, joints that move no mass (singular mass matrix).
Model ModelFromUrdfString(const std::string& urdf, const std::string& source_name = "URDF");

// (URDF file path) => model; a missing or unreadable file throws naming it.
Model ModelFromUrdfFile(const std::string& path);

}  // namespace armenv::dynamics
