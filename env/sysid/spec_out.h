// The fitted spec: the input spec's YAML with each moving link's fitted mass properties as an
// explicit link `inertial` (its shapes kept for geometry) and each joint's fitted damping,
// Coulomb friction and armature in `dynamics`; everything else as it was.
#pragma once

#include <Eigen/Core>
#include <string>

#include "env/dynamics/model.h"
#include "mjcf/model/spec.h"

namespace armenv::sysid {

// (input spec YAML text, its parsed spec, the dynamics model read from it, fitted standard
// parameters pi (regressor.h, 13 nv), header comment lines) => the fitted spec's YAML text,
// checked by parsing it back. Throws std::invalid_argument when a body matches no spec link or
// a fitted link is not physically consistent (the parser's message).
std::string FittedSpecYaml(const std::string& text, const model::RobotSpec& spec,
                           const dynamics::Model& model, const Eigen::VectorXd& pi,
                           const std::string& header);

// (parsed spec, the dynamics model read from it, fitted standard parameters pi (13 nv)) => the
// spec with the same changes as FittedSpecYaml makes to its text (each moving link's explicit
// inertial, each joint's damping, friction and armature), for specs without a YAML text (drawn
// ones). Throws std::invalid_argument when a body matches no spec link or joint.
model::RobotSpec FittedSpec(const model::RobotSpec& spec, const dynamics::Model& model,
                            const Eigen::VectorXd& pi);

}  // namespace armenv::sysid
