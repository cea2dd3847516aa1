// Headless batch rollouts into HDF5 (`armenv rollout`).
//
// Episode j (0 .. episodes-1) runs on env j % envs of a Batch, is reset with seed
// DeriveEnvSeed(seed, j), and its policy draws from its own RNG seeded
// DeriveEnvSeed(seed ^ kPolicySeedSalt, j): the data of episode j is the same for any --envs
// and --threads. Every episode runs until its LAST step (terminated, truncated or diverged).
//
// The dataset (env/sim/dataset.h) is written one episode at a time as episodes end, in the
// layout of RolloutOptions::format. Sharding: shard I of N runs the episodes j with j % N == I
// of the E episodes (same seeds, same indices), so the union of the N shards is the unsharded
// run, episode for episode.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "env/sim/batch.h"
#include "env/sim/dataset.h"
#include "env/sim/policy.h"

namespace armenv::sim {

// the built-in policies (env/sim/policy.h; pid-steps follows the track task's reference) and
// an external one
enum class RolloutPolicy {
  kRandom,    // BuiltinPolicy::kRandom: torques uniform in the effort limits (+-1 where unlimited)
  kZero,      // BuiltinPolicy::kZero: zero torques
  kPidSteps,  // BuiltinPolicy::kPidSteps: position targets = the track task's reference
  kExternal,  // RolloutOptions::external: a recorded action file or a policy process
};

// a policy outside the built-ins (env/sim/policy_process.h has the two the CLI offers)
class ExternalPolicy {
 public:
  virtual ~ExternalPolicy() = default;
  virtual ActionMode mode() const = 0;
  virtual std::string name() const = 0;
  // (n, episode indices (n), episode steps (n, 0 = the reset observation), observations
  // (n x obs_size)) => actions (n x nu). Throws std::runtime_error when it cannot act.
  virtual void Act(int n, const int* episodes, const int* steps, const double* observations,
                   double* actions) = 0;
};

// what RolloutOptions::progress reports, after every batch step
struct RolloutProgress {
  int episodes_done = 0;
  int episodes_total = 0;  // of this shard
  int64_t env_steps = 0;
  double fraction = 0;  // of the work, from episodes done and the steps of those running
  double seconds = 0;   // wall time since the start
};

struct RolloutOptions {
  int envs = 1;
  int episodes = 1;
  int threads = 1;
  RolloutPolicy policy = RolloutPolicy::kRandom;
  uint64_t seed = 0;
  std::shared_ptr<ExternalPolicy> external;  // for kExternal
  std::string out;                           // dataset path ("" = write nothing)
  DatasetFormat format = DatasetFormat::kArmenv;
  std::string dataset_id;  // minari ("" = armenv/<task>/<policy>-v0)
  std::string model_path;  // recorded as attributes
  std::string controllers_path;
  int shard_index = 0, shard_count = 1;  // run episodes j with j % shard_count == shard_index
  // per-step camera images (the observation renderer's "reach" view, the reach target drawn as
  // a red sphere of the success radius, at least 2.5 pixels): width x height, 0 = none; gzip
  // level of their chunks, -1 = uncompressed
  int camera_width = 0, camera_height = 0;
  int gzip_level = 4;
  // called after each batch step, from the calling thread
  std::function<void(const RolloutProgress&)> progress;
  // called with (episode index, its env) after each reset and after each step, before an
  // autoreset, from the calling thread, outside the timed stepping (videos use it)
  std::function<void(int, const Env&)> observer;
};

struct RolloutSummary {
  int episodes = 0;
  int64_t env_steps = 0;
  int64_t physics_steps = 0;
  double seconds = 0;         // wall time of the stepping (HDF5 writing and rendering excluded)
  double render_seconds = 0;  // wall time of the camera images
  double write_seconds = 0;   // wall time of the HDF5 writing
  double policy_seconds = 0;  // wall time of the policy choosing actions
  double total_seconds = 0;   // wall time of the whole rollout
};

// (arm) => the default step sequence for pid-steps: each actuated joint in turn (joint 4 first,
// as in the paper's Chart 4, then 1, 2, 3, 5, ...) steps by +0.5 rad (+0.05 m for slides,
// clamped to its range) at 0.5 s, 2 s, 3.5 s, ...; steps already taken are held.
std::vector<TrackStep> DefaultStepSequence(const ArmModel& arm);

// (arm, one of its envs after a reset or step) => whether its task has a goal drawn on images
// and videos; if so `pos` (3, m, world) is the goal as observed now (reach's target, a goal
// task's desired goal of 3 values: push's and pick_place's, lift's height above the object)
// and `radius` (m) the task's success threshold. Allocates (the observation); not for a step.
bool GoalMarker(const ArmModel& arm, const Env& env, double pos[3], double* radius);

// (arm, options) => summary; writes the dataset when options.out is set. Throws
// std::invalid_argument for bad options, std::runtime_error when HDF5, rendering or an external
// policy fails (naming what failed).
RolloutSummary RunRollout(std::shared_ptr<const ArmModel> arm, const RolloutOptions& options);

const char* RolloutPolicyName(RolloutPolicy policy);

}  // namespace armenv::sim
