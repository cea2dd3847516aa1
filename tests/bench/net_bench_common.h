// What the LCM benchmarks (net_bench, pool_bench) share: the bus they run on, the arm they
// serve and the median of samples.
#pragma once

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "env/sim/arm_model.h"

namespace armenv::bench {

// $ARMENV_BENCH_URL (udpm:// inside a network namespace), else memq://
inline std::string Url() {
  const char* u = std::getenv("ARMENV_BENCH_URL");
  return u ? u : "memq://";
}

// the paper arm ($ARMENV_BENCH_MODEL overrides), episodes that never end on their own
inline std::shared_ptr<const sim::ArmModel> Arm() {
  static auto arm = [] {
    std::string path = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.xml";
    if (std::getenv("ARMENV_BENCH_MODEL")) path = std::getenv("ARMENV_BENCH_MODEL");
    sim::EnvConfig config;
    config.max_episode_steps = 1 << 30;
    return sim::ArmModel::Load(path, "", config);
  }();
  return arm;
}

// (samples) => their median (the upper one of an even count)
inline double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

}  // namespace armenv::bench
