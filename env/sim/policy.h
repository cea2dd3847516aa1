// The built-in policies of `armenv rollout` and `armenv agent`, for any env whose action bounds
// are known (an ArmModel's ActionSpec in-process, a server's spec over the protocol):
//
//   random     torques uniform in the torque bounds (+-1 where a bound is infinite)
//   zero       zero torques
//   pid-steps  position targets: the env's own reference when there is one (the track task's
//              target, read from the observation: the paper's step responses), else a step
//              sequence of the policy's own, per joint the middle of the bounds, then a quarter of
//              their width up, back, down, back, switching every kPidStepsPeriod steps
//
// One BuiltinActor acts for one env (or one episode) and draws from its own RNG, so the actions
// of one env never depend on the others: seed it with DeriveEnvSeed(seed ^ kPolicySeedSalt, i).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "env/sim/arm_model.h"

namespace armenv::sim {

enum class BuiltinPolicy { kRandom, kZero, kPidSteps };

// the salt of the policies' seeds: an actor of seed s, env i draws from DeriveEnvSeed(s ^ salt, i)
inline constexpr uint64_t kPolicySeedSalt = 0x5eed0f9011c7ull;
// env steps between two targets of pid-steps' own step sequence
inline constexpr int kPidStepsPeriod = 50;

// "random", "zero", "pid-steps"
const char* BuiltinPolicyName(BuiltinPolicy policy);
// (name) => true and the policy, or false for a name that is none of them
bool ParseBuiltinPolicy(const std::string& name, BuiltinPolicy* policy);
// the action mode the policy's actions are in: position for pid-steps, torque otherwise
ActionMode BuiltinPolicyMode(BuiltinPolicy policy);

class BuiltinActor {
 public:
  // (policy, bounds of its mode (n each; infinite bounds become -1 / +1), n >= 0)
  BuiltinActor(BuiltinPolicy policy, const double* low, const double* high, int n);

  // (seed) => the RNG stream of random restarts from it (the others draw nothing)
  void Seed(uint64_t seed) { rng_.seed(seed); }
  // (step of the episode or run (>= 0; pid-steps' own sequence), reference targets (size()) or
  // null) => the action (size()). pid-steps copies a given reference and otherwise follows its
  // own sequence; the others ignore both arguments. Allocates nothing.
  void Act(int64_t step, const double* reference, double* action);

  BuiltinPolicy policy() const { return policy_; }
  int size() const { return static_cast<int>(low_.size()); }

 private:
  BuiltinPolicy policy_;
  std::vector<double> low_, high_;  // finite
  std::mt19937_64 rng_;
};

}  // namespace armenv::sim
