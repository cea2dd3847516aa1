#include "env/sim/policy.h"

#include <algorithm>
#include <cmath>

namespace armenv::sim {

namespace {

double Uniform01(std::mt19937_64* rng) { return static_cast<double>((*rng)() >> 11) * 0x1.0p-53; }

}  // namespace

const char* BuiltinPolicyName(BuiltinPolicy policy) {
  switch (policy) {
    case BuiltinPolicy::kZero:
      return "zero";
    case BuiltinPolicy::kPidSteps:
      return "pid-steps";
    default:
      return "random";
  }
}

bool ParseBuiltinPolicy(const std::string& name, BuiltinPolicy* policy) {
  for (BuiltinPolicy p : {BuiltinPolicy::kRandom, BuiltinPolicy::kZero, BuiltinPolicy::kPidSteps}) {
    if (name == BuiltinPolicyName(p)) {
      *policy = p;
      return true;
    }
  }
  return false;
}

ActionMode BuiltinPolicyMode(BuiltinPolicy policy) {
  return policy == BuiltinPolicy::kPidSteps ? ActionMode::kPosition : ActionMode::kTorque;
}

BuiltinActor::BuiltinActor(BuiltinPolicy policy, const double* low, const double* high, int n)
    : policy_(policy), low_(std::max(n, 0)), high_(std::max(n, 0)) {
  for (int k = 0; k < n; ++k) {
    low_[k] = std::isfinite(low[k]) ? low[k] : -1.0;
    high_[k] = std::isfinite(high[k]) ? high[k] : 1.0;
  }
}

void BuiltinActor::Act(int64_t step, const double* reference, double* action) {
  const int n = size();
  for (int k = 0; k < n; ++k) {
    double a = 0;
    if (policy_ == BuiltinPolicy::kRandom) {
      a = low_[k] + (high_[k] - low_[k]) * Uniform01(&rng_);
    } else if (policy_ == BuiltinPolicy::kPidSteps) {
      if (reference) {
        a = reference[k];
      } else {
        // the middle of the bounds, then a quarter of their width up, back, down, back
        const double mid = 0.5 * (low_[k] + high_[k]);
        const double amp = 0.25 * (high_[k] - low_[k]);
        const int64_t phase = (step / kPidStepsPeriod) % 4;
        a = mid + (phase == 1 ? amp : phase == 3 ? -amp : 0.0);
      }
    }
    action[k] = a;
  }
}

}  // namespace armenv::sim
