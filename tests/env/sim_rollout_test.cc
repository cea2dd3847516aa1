// Rollouts: the HDF5 layout read back through the HDF5 C API, identical data for any --envs and
// --threads, and the step sequence settling under the PID.
#include "env/sim/rollout.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "tests/env/sim_test_util.h"

namespace armenv::sim {
namespace {

// a joint has settled on its step when it is this close to the final reference, rad
constexpr double kSettleTolerance = 5e-3;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/" + name + "_" + std::to_string(getpid()) + ".h5";
}

// (file, dataset path) => its values as doubles and its dims
std::vector<double> ReadDoubles(hid_t file, const std::string& path, std::vector<hsize_t>* dims) {
  hid_t set = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  EXPECT_GE(set, 0) << path;
  if (set < 0) return {};
  hid_t space = H5Dget_space(set);
  const int rank = H5Sget_simple_extent_ndims(space);
  dims->assign(rank, 0);
  H5Sget_simple_extent_dims(space, dims->data(), nullptr);
  hsize_t n = 1;
  for (hsize_t d : *dims) n *= d;
  std::vector<double> v(n);
  if (n > 0) {
    EXPECT_GE(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  }
  H5Sclose(space);
  H5Dclose(set);
  return v;
}

uint64_t ReadSeedAttribute(hid_t file, const std::string& object) {
  uint64_t seed = 0;
  hid_t attr = H5Aopen_by_name(file, object.c_str(), "seed", H5P_DEFAULT, H5P_DEFAULT);
  EXPECT_GE(attr, 0);
  EXPECT_GE(H5Aread(attr, H5T_NATIVE_UINT64, &seed), 0);
  H5Aclose(attr);
  return seed;
}

RolloutOptions Options(int envs, int threads, RolloutPolicy policy, const std::string& out) {
  RolloutOptions o;
  o.envs = envs;
  o.threads = threads;
  o.episodes = 5;
  o.policy = policy;
  o.seed = 31;
  o.out = out;
  return o;
}

TEST(SimRollout, LayoutAndSameDataForAnyEnvsAndThreads) {
  EnvConfig c;
  c.max_episode_steps = 20;
  c.reset_noise = 0.2;
  c.task.kind = TaskKind::kReach;
  auto arm = testing::TestArm(c);
  const std::string a = TempPath("rollout_a"), b = TempPath("rollout_b");
  const RolloutSummary sa = RunRollout(arm, Options(1, 1, RolloutPolicy::kRandom, a));
  const RolloutSummary sb = RunRollout(arm, Options(3, 2, RolloutPolicy::kRandom, b));
  EXPECT_EQ(sa.episodes, 5);
  EXPECT_EQ(sa.env_steps, sb.env_steps);
  EXPECT_EQ(sa.physics_steps, sa.env_steps * 20);
  hid_t fa = H5Fopen(a.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t fb = H5Fopen(b.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(fa, 0);
  ASSERT_GE(fb, 0);
  EXPECT_EQ(ReadSeedAttribute(fa, "/"), 31u);
  for (int e = 0; e < 5; ++e) {
    char group[32];
    std::snprintf(group, sizeof(group), "/episode_%06d", e);
    EXPECT_EQ(ReadSeedAttribute(fa, group), DeriveEnvSeed(31, e));
    for (const char* name :
         {"observations", "actions", "rewards", "terminated", "truncated", "diverged"}) {
      std::vector<hsize_t> da, db;
      const auto va = ReadDoubles(fa, std::string(group) + "/" + name, &da);
      const auto vb = ReadDoubles(fb, std::string(group) + "/" + name, &db);
      EXPECT_EQ(va, vb) << group << "/" << name;
      EXPECT_EQ(da, db);
      ASSERT_FALSE(da.empty());
      // T steps (observations T+1)
      const hsize_t steps = std::string(name) == "observations" ? da[0] - 1 : da[0];
      EXPECT_GE(steps, 1u);
      EXPECT_LE(steps, 20u);
      if (std::string(name) == "observations") {
        EXPECT_EQ(da[1], static_cast<hsize_t>(arm->observation_spec().size));
      }
      if (std::string(name) == "actions") {
        EXPECT_EQ(da[1], 5u);
      }
    }
  }
  H5Fclose(fa);
  H5Fclose(fb);
  std::remove(a.c_str());
  std::remove(b.c_str());
}

TEST(SimRollout, StepSequenceSettlesOnEveryJoint) {
  EnvConfig probe;
  auto base = testing::TestArm(probe);
  EnvConfig c;
  c.task.kind = TaskKind::kTrack;
  c.task.steps = DefaultStepSequence(*base);
  c.max_episode_steps = 500;  // 10 s; the last step is at 6.5 s
  auto arm = testing::TestArm(c);
  Env env(arm);
  env.Reset(1);
  const ObservationField* target = arm->observation_spec().Find("target");
  std::vector<double> obs = env.Observe(), action(5);
  StepResult r;
  do {
    std::copy(obs.begin() + target->offset, obs.begin() + target->offset + 5, action.begin());
    r = env.Step(ActionMode::kPosition, action);
    obs = env.Observe();
  } while (r.step_type != StepType::kLast);
  EXPECT_FALSE(r.diverged);
  const std::vector<double>& final_q = c.task.steps.back().q;
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(obs[k], final_q[k], kSettleTolerance) << "joint " << k + 1;
    EXPECT_NEAR(obs[5 + k], 0.0, 10 * kSettleTolerance) << "joint " << k + 1;
  }
  // joint 4 moves first, as in the paper's Chart 4
  EXPECT_EQ(c.task.steps[0].q[3], 0.5);
  EXPECT_EQ(c.task.steps[0].q[0], 0.0);
}

TEST(SimRollout, BadOptionsAreErrors) {
  auto arm = testing::TestArm();
  // pid-steps needs the track task
  EXPECT_THROW((void)RunRollout(arm, Options(1, 1, RolloutPolicy::kPidSteps, "")),
               std::invalid_argument);
  EXPECT_THROW((void)RunRollout(arm, Options(0, 1, RolloutPolicy::kZero, "")),
               std::invalid_argument);
  EXPECT_THROW((void)RunRollout(arm, Options(1, 1, RolloutPolicy::kZero, "/nonexistent/x.h5")),
               std::runtime_error);
}

}  // namespace
}  // namespace armenv::sim
