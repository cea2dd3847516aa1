// The built-in tasks pinned bit for bit: digests of observations, rewards and episode flags over
// seeded episodes, recorded on the code before the task registry (issue 25 item 3) and kept
// since, so moving none, reach and track onto the registry changed no result. A golden file
// is the right tool here (STYLE.md 12: "golden files only where a regression needs pinning").
//
// Configs are written as YAML text, not through the C++ structs, so this file reads the same
// on both sides of the refactor. Only the joint action modes are driven (the Cartesian modes
// are not the tasks' and may change on their own).
#include <gtest/gtest.h>

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <string>
#include <vector>

#include "env/sim/env.h"
#include "env/sim/env_config.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

// seeded episodes per case, steps per episode run (autoresets included: max_episode_steps is
// below it)
constexpr int kEpisodes = 4;
constexpr int kStepsPerRun = 70;

// FNV-1a 64 over bytes
struct Digest {
  uint64_t h = 0xcbf29ce484222325ull;
  void Bytes(const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) {
      h ^= b[i];
      h *= 0x100000001b3ull;
    }
  }
  void Double(double v) { Bytes(&v, sizeof v); }
  void Int(int64_t v) { Bytes(&v, sizeof v); }
};

struct Digests {
  uint64_t spec = 0, obs = 0, reward = 0, flags = 0;
};

// (env config YAML) => digests of the spec and of kEpisodes seeded runs
// alternating position and torque actions drawn from a fixed sine pattern
Digests RunCase(const std::string& yaml) {
  const EnvConfig config = ParseEnvConfigYaml(yaml, "golden");
  auto arm = testing::TestArm(config, true);
  Digests out;
  Digest spec;
  for (const ObservationField& f : arm->observation_spec().fields) {
    spec.Bytes(f.name.data(), f.name.size());
    spec.Int(f.offset);
    spec.Int(f.size);
    for (double v : f.low) spec.Double(v);
    for (double v : f.high) spec.Double(v);
    spec.Bytes(f.unit.data(), f.unit.size());
  }
  spec.Bytes(arm->task().name(), std::strlen(arm->task().name()));
  out.spec = spec.h;
  Digest obs, reward, flags;
  const int nu = arm->nu();
  std::vector<double> action(nu);
  for (int e = 0; e < kEpisodes; ++e) {
    Env env(arm);
    env.Reset(1000 + 17 * e);
    for (double v : env.Observe()) obs.Double(v);
    for (int k = 0; k < kStepsPerRun; ++k) {
      const bool torque = (k / 10 + e) % 2 == 1;
      const ActionMode mode =
          torque ? ActionMode::kNormalizedTorque : ActionMode::kNormalizedPosition;
      for (int j = 0; j < nu; ++j) action[j] = 0.8 * std::sin(0.13 * k * (j + 1) + 0.7 * e + j);
      const StepResult r = env.Step(mode, action);
      for (double v : env.Observe()) obs.Double(v);
      reward.Double(r.reward);
      reward.Double(r.discount);
      flags.Int(static_cast<int>(r.step_type));
      flags.Int(r.terminated);
      flags.Int(r.truncated);
      flags.Int(r.success);
      flags.Int(r.diverged);
      flags.Int(r.action_clipped);
    }
  }
  out.obs = obs.h;
  out.reward = reward.h;
  out.flags = flags.h;
  return out;
}

struct Case {
  const char* name;
  std::string yaml;
};

std::string TrajectoryFile() {
  const std::string path = ::testing::TempDir() + "/armenv_golden_track.csv";
  FILE* f = std::fopen(path.c_str(), "w");
  std::fputs(
      "t,q1,q2,q3,q4,q5\n# a comment\n0.1,0.2,-0.3,0.4,0.1,0\n0.5,0,0.2,-0.2,0,0.5\n"
      "0.9,-0.4,0.1,0.3,-0.2,0.2\n",
      f);
  std::fclose(f);
  return path;
}

std::vector<Case> Cases() {
  const std::string common = "max_episode_steps: 30\nreset_noise: 0.05\n";
  return {
      {"none", common + "task: {kind: none}\n"},
      {"reach", common + "task: {kind: reach, success_threshold: 0.2}\n"},
      {"reach_shaped",
       common + "gravity_compensation: true\ntask:\n  kind: reach\n  success_threshold: 0.3\n"
                "  collision_free_targets: true\n  progress_weight: 20\n  progress_gamma: 0.97\n"
                "  success_reward: 10\n  control_cost_weight: 0.01\n"},
      {"reach_no_terminate",
       common + "task: {kind: reach, success_threshold: 0.3, terminate_on_success: false}\n"},
      {"reach_region",
       common +
           "task: {kind: reach}\nrandomize:\n  target_region: {scale: {uniform: [0.3, 0.6]}}\n"},
      {"track_steps", common + "task:\n  kind: track\n  control_cost_weight: 0.002\n  steps:\n"
                               "    - {time: 0.1, q: [0.2, -0.3, 0.4, 0.1, 0.0]}\n"
                               "    - {time: 0.3, q: [0.0, 0.2, -0.2, 0.0, 0.5]}\n"},
      {"track_file",
       common + "task: {kind: track, trajectory_file: \"" + TrajectoryFile() + "\"}\n"},
  };
}

TEST(SimTaskGolden, BuiltInTasksGiveTheRecordedBits) {
  // recorded on commit 21e90ca (before the task registry) by running this test with
  // ARMENV_PRINT_GOLDEN=1
  const Digests golden[] = {
#include "tests/env/sim/sim_task_golden.inc"
  };
  const std::vector<Case> cases = Cases();
  const bool print = std::getenv("ARMENV_PRINT_GOLDEN") != nullptr;
  ASSERT_EQ(std::size(golden), cases.size());
  for (size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(cases[i].name);
    const Digests d = RunCase(cases[i].yaml);
    if (print) {
      std::printf("    {0x%016" PRIx64 "ull, 0x%016" PRIx64 "ull, 0x%016" PRIx64
                  "ull, 0x%016" PRIx64 "ull},  // %s\n",
                  d.spec, d.obs, d.reward, d.flags, cases[i].name);
      continue;
    }
    EXPECT_EQ(d.spec, golden[i].spec) << "the observation spec changed";
    EXPECT_EQ(d.obs, golden[i].obs) << "observations changed";
    EXPECT_EQ(d.reward, golden[i].reward) << "rewards or discounts changed";
    EXPECT_EQ(d.flags, golden[i].flags) << "episode flags changed";
  }
}

// the reach task's config text, as WriteEnvConfigYaml writes it, is the text of before: the
// config attribute of datasets and every hash over it stay
TEST(SimTaskGolden, ReachConfigTextIsUnchanged) {
  const EnvConfig c = ParseEnvConfigYaml(
      "task:\n  kind: reach\n  success_threshold: 0.3\n  collision_free_targets: true\n"
      "  progress_weight: 20\n  progress_gamma: 0.97\n  success_reward: 10\n",
      "golden");
  const std::string text = WriteEnvConfigYaml(c);
  const std::string task = text.substr(text.find("task:"));
  EXPECT_EQ(task,
            "task:\n  kind: reach\n  control_cost_weight: 0.001\n  success_threshold: 0.3\n"
            "  terminate_on_success: true\n  collision_free_targets: true\n  success_reward: 10\n"
            "  progress_weight: 20\n  progress_gamma: 0.97\n");
}

}  // namespace
}  // namespace armenv::sim
