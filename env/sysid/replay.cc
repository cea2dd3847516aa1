// Replay of a recorded episode on a model built from a spec (see replay.h).
#include "env/sysid/replay.h"

#include <cmath>
#include <stdexcept>

#include "base/io/text_io.h"
#include "env/sim/arm_model.h"
#include "env/sim/env.h"
#include "mjcf/convert/convert.h"
#include "mjcf/model/urdf_writer.h"

namespace armenv::sysid {

std::string MjcfFromSpec(const model::RobotSpec& spec) {
  convert::ConvertOptions options;
  options.fuse_fixed = true;
  options.use_ros_package_path = false;
  // the collision pruning of scripts/regen_models.sh (the shipped paper arm's MJCF): without it
  // a fixed base touches the first link at every turn of joint 1
  options.prune.enabled = true;
  options.prune.explicit_pairs = true;
  return convert::ConvertUrdfString(model::SpecToUrdf(spec), spec.name + ".urdf", ".", options)
      .mjcf;
}

Eigen::MatrixXd RecordedQpos(const sim::RecordedEpisode& recorded, int nv) {
  int offset = 0, at = -1;
  for (const auto& [name, size] : recorded.fields) {
    if (name == "qpos" && size == nv) at = offset;
    offset += size;
  }
  if (at < 0)
    throw std::invalid_argument("the recording has no qpos field of " + std::to_string(nv));
  const int rows = static_cast<int>(recorded.observations.size() / recorded.obs_size);
  Eigen::MatrixXd q(rows, nv);
  for (int t = 0; t < rows; ++t) {
    for (int k = 0; k < nv; ++k) {
      q(t, k) = recorded.observations[static_cast<size_t>(t) * recorded.obs_size + at + k];
    }
  }
  return q;
}

Eigen::MatrixXd ReplayEpisode(const std::string& mjcf, const std::string& controllers_yaml,
                              const sim::RecordedEpisode& recorded, int episode) {
  sim::EnvConfig config = sim::ParseEnvConfigYaml(recorded.config_yaml, "the recording's config");
  const int steps = recorded.nu > 0 ? static_cast<int>(recorded.actions.size() / recorded.nu) : 0;
  config.max_episode_steps = std::max(steps, 1);
  auto arm = sim::ArmModel::FromStrings(mjcf, controllers_yaml, config);
  sim::ActionMode mode;
  if (!armenv::ParseActionMode(recorded.action_mode.c_str(), &mode)) {
    throw std::invalid_argument("the recording's action mode '" + recorded.action_mode +
                                "' is no action mode");
  }
  sim::Env env(arm);
  env.Reset(sim::DeriveEnvSeed(recorded.seed, static_cast<uint64_t>(episode)));
  const int nu = arm->nu();
  Eigen::MatrixXd q(steps + 1, nu);
  auto record = [&](int row) {
    const mjData* d = env.data();
    for (int k = 0; k < nu; ++k) q(row, k) = d->qpos[arm->joints()[k].qpos_adr];
  };
  record(0);
  sim::StepResult result;
  for (int t = 0; t < steps; ++t) {
    env.Step(mode, recorded.actions.data() + static_cast<size_t>(t) * recorded.nu, recorded.nu,
             &result);
    record(t + 1);
    if (env.episode_over() && t + 1 < steps) {
      // a diverged or terminated replay holds its last pose for the rest of the comparison
      for (int r = t + 2; r <= steps; ++r) q.row(r) = q.row(t + 1);
      break;
    }
  }
  return q;
}

Eigen::VectorXd RmsPerJoint(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  const int rows = static_cast<int>(std::min(a.rows(), b.rows()));
  Eigen::VectorXd out(a.cols());
  for (int k = 0; k < a.cols(); ++k) {
    out[k] =
        std::sqrt((a.col(k).head(rows) - b.col(k).head(rows)).squaredNorm() / std::max(rows, 1));
  }
  return out;
}

}  // namespace armenv::sysid
