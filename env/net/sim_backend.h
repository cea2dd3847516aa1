// The LCM server's Backend on env/sim's Batch: N envs of one ArmModel on a worker pool.
//
// Mapping (docs/protocol.md):
//   - modes: torque (kModeTorque) always, position (kModePosition) and normalized_position
//     when the model has gains, normalized_torque when every effort limit is finite; the action
//     bounds are the ArmModel's ActionSpec of each mode; action_clipped is StepResult's;
//   - observation: the ArmModel's ObservationSpec, fields and bounds as they are;
//   - reset options: target_x/target_y/target_z (reach; all three or none) and q_JOINT (the
//     initial position of an actuated joint; the others start at qpos0);
//   - a reset without seeds continues each env's own RNG stream (Env::ResetUnseeded), the
//     stream of its last seed, or DeriveEnvSeed(base, i) before any: reset(seed=s) then reset()
//     is reproducible, and an unseeded reset is the episode an autoreset would have begun;
//   - sim's StatusError is the reply's status as it is (one StatusCode, numbered as on the wire);
//     Batch and Env validate the ids, the mode and the actions (the server checks the wire);
//   - camera images (EnableCamera): one render::Camera shared by all envs, drawing env i's
//     current state on request; its failures are INTERNAL error replies, never a crash.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "env/net/backend.h"
#include "env/render/camera.h"
#include "env/sim/arm_model.h"
#include "env/sim/batch.h"

namespace armenv::net {

class SimBackend : public Backend {
 public:
  // (model, envs >= 1, worker threads >= 1, base seed for unseeded resets)
  SimBackend(std::shared_ptr<const sim::ArmModel> model, int num_envs, int num_threads = 1,
             uint64_t base_seed = 0);

  const EnvSpec& spec() const override { return spec_; }
  void Reset(const std::vector<int32_t>& env_ids, const std::vector<int64_t>* seeds,
             const ResetOptionValues& options, FlatBatchReply* out) override;
  void Step(const std::vector<int32_t>& env_ids, int8_t mode, ConstSpan<double> actions,
            FlatBatchReply* out) override;
  void Observe(const std::vector<int32_t>& env_ids, FlatBatchReply* out) override;
  void JointState(int env_id, double* time, double* position, double* velocity,
                  double* effort) override;
  void Image(int32_t env_id, armenv_msgs::image_reply_t* out) override;

  // (render options) => camera images served at options' size and camera; spec() then says
  // so. Call before the Server is made (it reads the spec once). An error Status (no EGL, a
  // bad size or camera) leaves the backend without a camera.
  [[nodiscard]] render::Status EnableCamera(const render::RenderOptions& options);

  const sim::Batch& batch() const { return batch_; }
  sim::Batch& batch() { return batch_; }

 private:
  std::shared_ptr<const sim::ArmModel> model_;
  sim::Batch batch_;
  EnvSpec spec_;
  uint64_t base_seed_;
  // scratch, grown on demand (actions and observations are the request's and the reply's own
  // flat arrays: no copies)
  std::vector<sim::StepResult> results_;          // (n)
  std::vector<uint64_t> seeds_;                   // (n)
  std::vector<sim::ResetOptions> reset_options_;  // (n)
  std::unique_ptr<render::Camera> camera_;        // null without a camera
};

// (model) => the MJCF's joint_state publish rate (custom numeric armenv_publish_rate), Hz, or 0
double ModelPublishRate(const mjModel* m);

}  // namespace armenv::net
