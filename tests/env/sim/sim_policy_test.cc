// The built-in policies (env/sim/policy.h): names, modes, bounds, determinism per seed, the step
// sequence of pid-steps, and the rollouts acting through them.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "env/sim/policy.h"
#include "env/sim/rollout.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kDraws = 4000;
// the mean of kDraws uniform draws on [0, 1] is within 5 standard deviations (0.0046) of 1/2
constexpr double kMeanTolerance = 0.023;

TEST(BuiltinPolicy, NamesAndModes) {
  for (BuiltinPolicy p : {BuiltinPolicy::kRandom, BuiltinPolicy::kZero, BuiltinPolicy::kPidSteps}) {
    BuiltinPolicy parsed = BuiltinPolicy::kZero;
    ASSERT_TRUE(ParseBuiltinPolicy(BuiltinPolicyName(p), &parsed)) << BuiltinPolicyName(p);
    EXPECT_EQ(parsed, p);
  }
  EXPECT_STREQ(BuiltinPolicyName(BuiltinPolicy::kPidSteps), "pid-steps");
  BuiltinPolicy untouched = BuiltinPolicy::kZero;
  for (const char* bad : {"", "Random", "pid_steps", "external", "random "}) {
    EXPECT_FALSE(ParseBuiltinPolicy(bad, &untouched)) << bad;
    EXPECT_EQ(untouched, BuiltinPolicy::kZero);
  }
  EXPECT_EQ(BuiltinPolicyMode(BuiltinPolicy::kPidSteps), ActionMode::kPosition);
  EXPECT_EQ(BuiltinPolicyMode(BuiltinPolicy::kRandom), ActionMode::kTorque);
  EXPECT_EQ(BuiltinPolicyMode(BuiltinPolicy::kZero), ActionMode::kTorque);
}

TEST(BuiltinPolicy, RandomIsUniformInTheBoundsAndRepeatsPerSeed) {
  const std::vector<double> low = {-2, 0, -kInf}, high = {2, 10, kInf};
  BuiltinActor a(BuiltinPolicy::kRandom, low.data(), high.data(), 3);
  BuiltinActor b(BuiltinPolicy::kRandom, low.data(), high.data(), 3);
  BuiltinActor c(BuiltinPolicy::kRandom, low.data(), high.data(), 3);
  a.Seed(11);
  b.Seed(11);
  c.Seed(12);
  // an unbounded joint falls back to [-1, 1]
  const double lo[3] = {-2, 0, -1}, hi[3] = {2, 10, 1};
  double sum[3] = {0, 0, 0};
  int differ = 0;
  for (int k = 0; k < kDraws; ++k) {
    double xa[3], xb[3], xc[3];
    a.Act(k, nullptr, xa);
    b.Act(k, nullptr, xb);
    c.Act(k, nullptr, xc);
    for (int j = 0; j < 3; ++j) {
      ASSERT_GE(xa[j], lo[j]);
      ASSERT_LT(xa[j], hi[j]);
      ASSERT_EQ(xa[j], xb[j]) << "same seed, draw " << k;
      differ += xa[j] != xc[j];
      sum[j] += (xa[j] - lo[j]) / (hi[j] - lo[j]);
    }
  }
  EXPECT_GT(differ, 3 * kDraws - 3);  // another seed, other draws
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(sum[j] / kDraws, 0.5, kMeanTolerance) << "joint " << j;
  // reseeding restarts the stream
  a.Seed(11);
  b.Seed(11);
  double xa[3], xb[3];
  for (int k = 0; k < 3; ++k) b.Act(k, nullptr, xb);
  b.Seed(11);
  a.Act(0, nullptr, xa);
  b.Act(0, nullptr, xb);
  for (int j = 0; j < 3; ++j) EXPECT_EQ(xa[j], xb[j]);
}

TEST(BuiltinPolicy, ZeroIsZero) {
  const std::vector<double> low = {-2, -3}, high = {2, 3};
  BuiltinActor z(BuiltinPolicy::kZero, low.data(), high.data(), 2);
  const double reference[2] = {0.5, 0.7};
  double x[2] = {9, 9};
  z.Act(7, reference, x);
  EXPECT_EQ(x[0], 0.0);
  EXPECT_EQ(x[1], 0.0);
}

TEST(BuiltinPolicy, PidStepsFollowsTheReferenceElseItsOwnSequence) {
  const std::vector<double> low = {-1, 0}, high = {3, 2};
  BuiltinActor p(BuiltinPolicy::kPidSteps, low.data(), high.data(), 2);
  const double reference[2] = {0.25, -0.5};
  double x[2];
  p.Act(123, reference, x);
  EXPECT_EQ(x[0], 0.25);
  EXPECT_EQ(x[1], -0.5);
  // without one: the middle (1, 1), a quarter of the width up (+1, +0.5), back, down, back
  const double expected[5][2] = {{1, 1}, {2, 1.5}, {1, 1}, {0, 0.5}, {1, 1}};
  for (int phase = 0; phase < 5; ++phase) {
    for (int64_t k : {int64_t{0}, int64_t{kPidStepsPeriod - 1}}) {
      p.Act(phase * kPidStepsPeriod + k, nullptr, x);
      EXPECT_DOUBLE_EQ(x[0], expected[phase][0]) << "phase " << phase << " step " << k;
      EXPECT_DOUBLE_EQ(x[1], expected[phase][1]) << "phase " << phase << " step " << k;
    }
  }
}

TEST(BuiltinPolicy, NoJointsNoActions) {
  BuiltinActor none(BuiltinPolicy::kRandom, nullptr, nullptr, 0);
  EXPECT_EQ(none.size(), 0);
  none.Act(0, nullptr, nullptr);  // writes nothing
}

// a rollout's random torques are the actor's draws: episode j's actor seeded
// DeriveEnvSeed(seed ^ kPolicySeedSalt, j), in the torque bounds, whatever env runs it
TEST(BuiltinPolicy, RolloutsActThroughTheActors) {
  EnvConfig config;
  config.max_episode_steps = 12;
  auto arm = testing::TestArm(config);
  RolloutOptions o;
  o.envs = 2;
  o.episodes = 3;
  o.seed = 5;
  o.policy = RolloutPolicy::kRandom;
  // (episode) => the efforts applied at each of its steps (torque mode: the clipped action,
  // which is the action itself inside the bounds)
  std::vector<std::vector<double>> efforts(o.episodes);
  o.observer = [&](int episode, const Env& env) {
    if (env.episode_step() == 0) return;  // the reset, no action yet
    efforts[episode].insert(efforts[episode].end(), env.effort(), env.effort() + arm->nu());
  };
  const RolloutSummary summary = RunRollout(arm, o);
  ASSERT_EQ(summary.episodes, o.episodes);
  const ActionSpec& spec = arm->action_spec(ActionMode::kTorque);
  for (int j = 0; j < o.episodes; ++j) {
    BuiltinActor actor(BuiltinPolicy::kRandom, spec.low.data(), spec.high.data(), arm->nu());
    actor.Seed(DeriveEnvSeed(o.seed ^ kPolicySeedSalt, j));
    ASSERT_EQ(efforts[j].size(), static_cast<size_t>(config.max_episode_steps * arm->nu()));
    std::vector<double> action(arm->nu());
    for (int k = 0; k < config.max_episode_steps; ++k) {
      actor.Act(k, nullptr, action.data());
      for (int i = 0; i < arm->nu(); ++i) {
        EXPECT_EQ(efforts[j][k * arm->nu() + i], action[i]) << "episode " << j << " step " << k;
      }
    }
  }
}

}  // namespace
}  // namespace armenv::sim
