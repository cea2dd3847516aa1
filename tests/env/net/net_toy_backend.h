// A tiny deterministic Backend for the protocol tests: each env is a chain of first-order
// joints (position mode: q += kGain (target - q); torque mode: q += kTorqueScale u), so every
// step's effect is exact and a lost or doubled step shows in the state and in the per-env step
// counters. The real env (SimBackend) is tested against the same properties in net_sim_test.
// As Backend says, the server checks only the wire: the toy validates what a request asks of
// its envs (ids, mode, finite actions, step before reset) as sim::Batch does for SimBackend.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "env/net/backend.h"
#include "env/net/protocol.h"

namespace armenv::net::testing {

class ToyBackend : public Backend {
 public:
  static constexpr double kGain = 0.5;
  static constexpr double kTorqueScale = 0.01;

  ToyBackend(int num_envs, int num_joints, int max_episode_steps = 0, int extra_obs = 0)
      : q_(num_envs, std::vector<double>(num_joints, 0.0)),
        steps_(num_envs, 0),
        resets_(num_envs, 0),
        episode_step_(num_envs, 0),
        was_reset_(num_envs, 0) {
    spec_.model_name = "toy";
    spec_.task = "none";
    spec_.num_envs = num_envs;
    spec_.physics_timestep = 0.001;
    spec_.control_timestep = 0.02;
    spec_.max_episode_steps = max_episode_steps;
    for (int j = 0; j < num_joints; ++j) {
      spec_.joint_names.push_back("j" + std::to_string(j + 1));
      spec_.position_limited.push_back(1);
      spec_.position_lower.push_back(-3);
      spec_.position_upper.push_back(3);
      spec_.velocity_limit.push_back(0);
      spec_.effort_limit.push_back(100);
    }
    spec_.modes = {{kModePosition, "position", std::vector<double>(num_joints, -3),
                    std::vector<double>(num_joints, 3), "rad|m"},
                   {kModeTorque, "torque", std::vector<double>(num_joints, -100),
                    std::vector<double>(num_joints, 100), "N·m|N"}};
    spec_.action_dim = num_joints;
    // observation: qpos, then the episode step, then `extra_obs` zeros (to make big replies)
    auto unbounded = [](const char* name, int size) {
      return sim::FieldDecl{name, "", std::vector<double>(size, -INFINITY),
                            std::vector<double>(size, INFINITY)};
    };
    spec_.observation.Append(unbounded("qpos", num_joints));
    spec_.observation.Append(unbounded("episode_step", 1));
    if (extra_obs) spec_.observation.Append(unbounded("padding", extra_obs));
    spec_.obs_dim = spec_.observation.size;
    spec_.reset_options = {{"q0", "rad", -3, 3}};
  }

  const EnvSpec& spec() const override { return spec_; }

  void Reset(const std::vector<int32_t>& ids, const std::vector<int64_t>* seeds,
             const ResetOptionValues& options, FlatBatchReply* out) override {
    CheckIds(ids);
    double q0 = 0;
    for (const auto& [name, value] : options) {
      if (name == "q0") q0 = value;
    }
    for (size_t i = 0; i < ids.size(); ++i) {
      // a seed shifts the start so that tests can see seeds arrive
      const double shift = seeds ? static_cast<double>((*seeds)[i] % 7) * 0.1 : 0.0;
      for (double& q : q_[ids[i]]) q = q0 + shift;
      episode_step_[ids[i]] = 0;
      ++resets_[ids[i]];
      was_reset_[ids[i]] = 1;
      Fill(ids[i], i, out);
      out->step_type[i] = kStepFirst;
    }
  }

  void Step(const std::vector<int32_t>& ids, int8_t mode, ConstSpan<double> actions,
            FlatBatchReply* out) override {
    CheckIds(ids);
    const size_t dim = static_cast<size_t>(spec_.action_dim);
    if (mode != kModePosition && mode != kModeTorque) {
      throw StatusError(
          StatusCode::kInvalidArgument,
          "unknown action mode " + std::to_string(mode) + " (known: position=1, torque=2)");
    }
    for (size_t i = 0; i < ids.size(); ++i) {
      for (size_t j = 0; j < dim; ++j) {
        if (!std::isfinite(actions[i * dim + j])) {
          throw StatusError(StatusCode::kInvalidArgument, "env " + std::to_string(ids[i]) +
                                                              ": action[" + std::to_string(j) +
                                                              "] is not finite");
        }
      }
      if (!was_reset_[ids[i]]) {
        throw StatusError(StatusCode::kFailedPrecondition,
                          "env " + std::to_string(ids[i]) + ": step before the first reset");
      }
    }
    for (size_t i = 0; i < ids.size(); ++i) {
      auto& q = q_[ids[i]];
      const double* a = actions.data + i * dim;
      for (size_t j = 0; j < q.size(); ++j) {
        q[j] += mode == kModePosition ? kGain * (a[j] - q[j]) : kTorqueScale * a[j];
      }
      ++steps_[ids[i]];
      ++episode_step_[ids[i]];
      Fill(ids[i], i, out);
      double cost = 0;
      for (double v : q) cost += v * v;
      out->reward[i] = -cost;
      const bool truncated =
          spec_.max_episode_steps > 0 && episode_step_[ids[i]] >= spec_.max_episode_steps;
      out->truncated[i] = truncated;
      out->step_type[i] = truncated ? kStepLast : kStepMid;
    }
  }

  void Observe(const std::vector<int32_t>& ids, FlatBatchReply* out) override {
    CheckIds(ids);
    for (size_t i = 0; i < ids.size(); ++i) Fill(ids[i], i, out);
  }

  void JointState(int env, double* time, double* position, double* velocity,
                  double* effort) override {
    *time = episode_step_[env] * spec_.control_timestep;
    for (size_t j = 0; j < q_[env].size(); ++j) {
      position[j] = q_[env][j];
      velocity[j] = 0;
      effort[j] = 0;
    }
  }

  const std::vector<double>& q(int env) const { return q_[env]; }
  int64_t steps(int env) const { return steps_[env]; }
  int64_t resets(int env) const { return resets_[env]; }

 private:
  // => throws NOT_FOUND for an id out of range, INVALID_ARGUMENT for a repeated one
  void CheckIds(const std::vector<int32_t>& ids) const {
    std::vector<uint8_t> seen(q_.size(), 0);
    for (int32_t id : ids) {
      if (id < 0 || id >= static_cast<int32_t>(q_.size())) {
        throw StatusError(StatusCode::kNotFound, "unknown env id " + std::to_string(id));
      }
      if (seen[id]++) {
        throw StatusError(StatusCode::kInvalidArgument,
                          "env id " + std::to_string(id) + " appears twice");
      }
    }
  }

  void Fill(int env, size_t row, FlatBatchReply* out) const {
    const auto& q = q_[env];
    double* obs = out->row(static_cast<int>(row));
    for (size_t j = 0; j < q.size(); ++j) obs[j] = q[j];
    obs[q.size()] = episode_step_[env];
    out->episode_step[row] = episode_step_[env];
  }

  EnvSpec spec_;
  std::vector<std::vector<double>> q_;
  std::vector<int64_t> steps_;
  std::vector<int64_t> resets_;
  std::vector<int> episode_step_;
  std::vector<uint8_t> was_reset_;
};

}  // namespace armenv::net::testing
