// Headless batch rollouts into HDF5 (`armenv rollout`).
//
// Episode j (0 .. episodes-1) runs on env j % envs of a Batch, is reset with seed
// DeriveEnvSeed(seed, j), and its policy draws from its own RNG seeded
// DeriveEnvSeed(seed ^ kPolicySeedSalt, j): the data of episode j is the same for any --envs
// and --threads. Every episode runs until its LAST step (terminated, truncated or diverged).
//
// HDF5 layout (readable with h5py):
//   /                      attributes: model_hash, config (EnvConfig YAML), seed (uint64),
//                          policy, action_mode, model, controllers, observation_fields
//                          ("name:offset:size,..."), episodes (int64)
//   /episode_000000/       one group per episode (6-digit index), attributes: seed (the episode's
//                          reset seed, uint64), env (int64), model_hash, config
//     observations         float64 (T+1 x obs_size): the reset observation, then one per step
//     actions              float64 (T x nu): the actions sent (in action_mode)
//     rewards              float64 (T)
//     terminated           uint8 (T)
//     truncated            uint8 (T)
//     diverged             uint8 (T)
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "env/sim/batch.h"

namespace armenv::sim {

enum class RolloutPolicy {
  kRandom,    // torques uniform in the effort limits (+-1 where unlimited)
  kZero,      // zero torques
  kPidSteps,  // position targets = the track task's reference (the paper's step responses)
};

inline constexpr uint64_t kPolicySeedSalt = 0x5eed0f9011c7ull;

struct RolloutOptions {
  int envs = 1;
  int episodes = 1;
  int threads = 1;
  RolloutPolicy policy = RolloutPolicy::kRandom;
  uint64_t seed = 0;
  std::string out;         // HDF5 path ("" = write nothing)
  std::string model_path;  // recorded as attributes
  std::string controllers_path;
  // called after each finished episode with (finished, total), from the calling thread
  std::function<void(int, int)> progress;
  // called with (episode index, its env) after each reset and after each step, before an
  // autoreset, from the calling thread, outside the timed stepping (videos use it)
  std::function<void(int, const Env&)> observer;
};

struct RolloutSummary {
  int episodes = 0;
  int64_t env_steps = 0;
  int64_t physics_steps = 0;
  double seconds = 0;  // wall time of the stepping (HDF5 writing excluded)
};

// (arm) => the default step sequence for pid-steps: each actuated joint in turn (joint 4 first,
// as in the paper's Chart 4, then 1, 2, 3, 5, ...) steps by +0.5 rad (+0.05 m for slides,
// clamped to its range) at 0.5 s, 2 s, 3.5 s, ...; steps already taken are held.
std::vector<TrackStep> DefaultStepSequence(const ArmModel& arm);

// (arm, options) => summary; writes the HDF5 file when options.out is set. Throws
// std::invalid_argument for bad options, std::runtime_error when HDF5 fails (naming the file).
RolloutSummary RunRollout(std::shared_ptr<const ArmModel> arm, const RolloutOptions& options);

const char* RolloutPolicyName(RolloutPolicy policy);

}  // namespace armenv::sim
