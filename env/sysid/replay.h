// The fitted model against the data: a spec built into an env (spec -> URDF -> MJCF -> ArmModel,
// the pipeline of `armenv model urdf` and `urdf2mjcf`) replays a recorded episode's actions, and
// its joint trajectory is compared with the recorded one.
#pragma once

#include <Eigen/Core>
#include <string>

#include "env/sim/dataset.h"
#include "mjcf/model/spec.h"

namespace armenv::sysid {

// (spec) => MJCF text: SpecToUrdf (each joint's armature as armenv's <dynamics armature=...>),
// then urdf2mjcf's conversion as scripts/regen_models.sh runs it (motor actuators, fixed tool
// link fused, --prune-collisions --contact-pairs), which makes it MuJoCo's armature: the path
// `armenv model urdf` + `urdf2mjcf` takes. Throws ConvertError or model::SpecError.
std::string MjcfFromSpec(const model::RobotSpec& spec);

// (MJCF text, controllers YAML text ("" = the MJCF's numerics), recorded episode, its index in
// the run) => the simulated qpos ((T+1) x nu): an env with the recording's config (all its
// steps, no truncation before) reset with the recording's seed for that episode
// (DeriveEnvSeed(seed, episode)), then stepped with the recorded actions in the recorded mode.
// Throws std::invalid_argument when the mode is unknown or the actions do not fit the model.
Eigen::MatrixXd ReplayEpisode(const std::string& mjcf, const std::string& controllers_yaml,
                              const sim::RecordedEpisode& recorded, int episode);

// (recorded episode, model joints nv) => its qpos ((T+1) x nv)
Eigen::MatrixXd RecordedQpos(const sim::RecordedEpisode& recorded, int nv);

// (a, b, both (T+1) x nv) => the RMS of a - b per joint (nv)
Eigen::VectorXd RmsPerJoint(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

}  // namespace armenv::sysid
