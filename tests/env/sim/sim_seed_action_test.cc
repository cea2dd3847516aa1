// Env seeding (an unseeded reset continues the env's stream; one per-env seed rule) and the
// actions a learner uses (finite bounds for every joint, normalized modes, clip / reject of
// out-of-range values), issue 12 items 3 and 4.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "env/sim/batch.h"
#include "env/sim/env.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

using testing::Snap;
using testing::TestArm;

// the test arm's reach target in an observation
std::vector<double> Target(const Env& env) {
  const ObservationField* f = env.model().observation_spec().Find("target");
  const std::vector<double> obs = env.Observe();
  return std::vector<double>(obs.begin() + f->offset, obs.begin() + f->offset + f->size);
}

EnvConfig Reach(int max_episode_steps = 500) {
  EnvConfig c;
  c.task.name = "reach";
  c.max_episode_steps = max_episode_steps;
  return c;
}

// (env, steps, seed of the actions) => that many random torque steps
void RandomSteps(Env* env, int steps, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-5, 5);
  for (int k = 0; k < steps; ++k) {
    std::vector<double> a(env->action_size());
    for (double& x : a) x = u(rng);
    (void)env->Step(ActionMode::kTorque, a);
  }
}

TEST(SimEnvSeeding, UnseededResetsContinueTheSeededStream) {
  EnvConfig c = Reach();
  c.task.params.SetBool("terminate_on_success", false);  // no autoreset inside the random steps
  auto arm = TestArm(c);
  Env a(arm), b(arm);
  std::vector<std::vector<double>> targets_a, targets_b;
  for (Env* env : {&a, &b}) {
    auto& targets = env == &a ? targets_a : targets_b;
    env->Reset(5);
    targets.push_back(Target(*env));
    RandomSteps(env, env == &a ? 3 : 17, 1);  // what happens in an episode does not matter
    env->ResetUnseeded();
    targets.push_back(Target(*env));
    env->ResetUnseeded();
    targets.push_back(Target(*env));
  }
  EXPECT_EQ(targets_a, targets_b);
  EXPECT_NE(targets_a[0], targets_a[1]);
  EXPECT_NE(targets_a[1], targets_a[2]);
  // reseeding restarts the stream
  a.Reset(5);
  EXPECT_EQ(Target(a), targets_a[0]);
  a.ResetUnseeded();
  EXPECT_EQ(Target(a), targets_a[1]);
}

TEST(SimEnvSeeding, AutoresetBeginsTheEpisodeAnUnseededResetWould) {
  auto arm = TestArm(Reach(3));
  Env autoreset(arm), reset(arm);
  const std::vector<double> zero(arm->nu(), 0.0);
  for (Env* env : {&autoreset, &reset}) {
    env->Reset(8);
    for (int k = 0; k < 3; ++k) (void)env->Step(ActionMode::kTorque, zero);
    ASSERT_TRUE(env->episode_over());
  }
  const StepResult r = autoreset.Step(ActionMode::kTorque, zero);
  EXPECT_EQ(r.step_type, StepType::kFirst);
  reset.ResetUnseeded();
  EXPECT_TRUE(Snap(autoreset) == Snap(reset));
  EXPECT_EQ(Target(autoreset), Target(reset));
  // and both go on identically
  (void)autoreset.Step(ActionMode::kTorque, {1, 2, 3, 4, 5});
  (void)reset.Step(ActionMode::kTorque, {1, 2, 3, 4, 5});
  EXPECT_TRUE(Snap(autoreset) == Snap(reset));
}

TEST(SimEnvSeeding, OnePerEnvSeedRuleEverywhere) {
  auto arm = TestArm(Reach());
  // DeriveEnvSeed is seed + index (Gymnasium's SyncVectorEnv), wrapping at 2^64
  EXPECT_EQ(DeriveEnvSeed(100, 3), 103u);
  EXPECT_EQ(DeriveEnvSeed(~0ull, 2), 1u);
  constexpr int kEnvs = 4;
  Batch batch(arm, kEnvs);
  batch.ResetAll(100);
  for (int k = 0; k < kEnvs; ++k) {
    Env single(arm);
    single.Reset(100 + k);
    EXPECT_TRUE(Snap(batch.env(k)) == Snap(single)) << "env " << k;
  }
  // neighbouring seeds give unrelated targets (Env hashes the seed)
  EXPECT_NE(Target(batch.env(0)), Target(batch.env(1)));
  // an env never seeded draws from its initial stream: seed 0 for an Env, DeriveEnvSeed(base, i)
  // for env i of a Batch seeded `base` (Batch::Seed; the constructor's base is 0)
  Env fresh(arm), zero(arm);
  fresh.ResetUnseeded();
  zero.Reset(0);
  EXPECT_TRUE(Snap(fresh) == Snap(zero));
  Batch unseeded(arm, kEnvs);
  unseeded.Seed(9);
  const int ids[] = {2, 0};
  unseeded.Reset(ids, 2, nullptr, nullptr, nullptr);
  for (int i : ids) {
    Env single(arm);
    single.Reset(9 + i);
    EXPECT_TRUE(Snap(unseeded.env(i)) == Snap(single)) << "env " << i;
  }
}

TEST(SimEnvActions, EveryJointHasFiniteBoundsInEveryMode) {
  auto arm = TestArm();
  ASSERT_FALSE(arm->joints()[4].limited);  // the test arm's continuous joint
  EXPECT_TRUE(arm->effort_limited());
  for (ActionMode mode : {ActionMode::kTorque, ActionMode::kPosition, ActionMode::kNormalizedTorque,
                          ActionMode::kNormalizedPosition}) {
    const ActionSpec& s = arm->action_spec(mode);
    EXPECT_EQ(s.mode, mode);
    ASSERT_EQ(s.size, arm->nu());
    for (int k = 0; k < s.size; ++k) {
      EXPECT_TRUE(std::isfinite(s.low[k]) && std::isfinite(s.high[k]) && s.low[k] < s.high[k])
          << ActionModeName(mode) << " " << k;
      if (IsNormalizedMode(mode)) {
        EXPECT_EQ(s.low[k], -1.0);
        EXPECT_EQ(s.high[k], 1.0);
      }
    }
  }
  const ActionSpec& position = arm->action_spec(ActionMode::kPosition);
  EXPECT_EQ(position.low[4], -M_PI);  // one turn: every angle has an equivalent target there
  EXPECT_EQ(position.high[4], M_PI);
  EXPECT_EQ(position.low[1], arm->joints()[1].range[0]);
  EXPECT_EQ(position.high[1], arm->joints()[1].range[1]);
  const ActionSpec& torque = arm->action_spec(ActionMode::kTorque);
  EXPECT_EQ(torque.high[1], 80.0);
}

TEST(SimEnvActions, NormalizedModesAreTheLinearlyMappedPhysicalModes) {
  auto arm = TestArm(Reach());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (ActionMode mode : {ActionMode::kNormalizedPosition, ActionMode::kNormalizedTorque}) {
    const ActionMode physical = IsPositionMode(mode) ? ActionMode::kPosition : ActionMode::kTorque;
    const ActionSpec& s = arm->action_spec(physical);
    Env normalized(arm), direct(arm);
    normalized.Reset(4);
    direct.Reset(4);
    for (int step = 0; step < 30; ++step) {
      std::vector<double> a(arm->nu()), mapped(arm->nu());
      for (int k = 0; k < arm->nu(); ++k) {
        a[k] = u(rng);
        mapped[k] = s.low[k] + 0.5 * (a[k] + 1.0) * (s.high[k] - s.low[k]);
      }
      const StepResult rn = normalized.Step(mode, a);
      const StepResult rd = direct.Step(physical, mapped);
      EXPECT_EQ(rn.reward, rd.reward);
      EXPECT_FALSE(rn.action_clipped);
      ASSERT_TRUE(Snap(normalized) == Snap(direct)) << ActionModeName(mode) << " step " << step;
    }
    // the ends of [-1, 1] are the bounds
    Env low(arm), at_bound(arm);
    low.Reset(1);
    at_bound.Reset(1);
    (void)low.Step(mode, std::vector<double>(arm->nu(), -1.0));
    (void)at_bound.Step(physical, s.low);
    EXPECT_TRUE(Snap(low) == Snap(at_bound)) << ActionModeName(mode);
  }
}

TEST(SimEnvActions, OutOfRangeValuesAreClippedAndReported) {
  auto arm = TestArm(Reach());
  const ActionSpec& position = arm->action_spec(ActionMode::kPosition);
  struct Case {
    ActionMode mode;
    std::vector<double> outside, clipped;
  };
  const std::vector<Case> cases = {
      // beyond joint 1's range and beyond one turn on the continuous joint 4
      {ActionMode::kPosition,
       {0.1, position.high[1] + 0.5, 0, 0, 4.0},
       {0.1, position.high[1], 0, 0, M_PI}},
      {ActionMode::kNormalizedPosition, {0.2, -1.5, 0, 3, 0}, {0.2, -1, 0, 1, 0}},
      {ActionMode::kTorque, {0, 1000, 0, 0, 0}, {0, 80, 0, 0, 0}},
      {ActionMode::kNormalizedTorque, {0, 0, -1.01, 0, 0}, {0, 0, -1, 0, 0}},
  };
  for (const Case& c : cases) {
    Env out(arm), in(arm);
    out.Reset(2);
    in.Reset(2);
    const StepResult ro = out.Step(c.mode, c.outside);
    const StepResult ri = in.Step(c.mode, c.clipped);
    EXPECT_TRUE(ro.action_clipped) << ActionModeName(c.mode);
    EXPECT_FALSE(ri.action_clipped) << ActionModeName(c.mode);
    EXPECT_TRUE(Snap(out) == Snap(in)) << ActionModeName(c.mode);
  }
}

TEST(SimEnvActions, PositionPolicyRejectRefusesAndChangesNothing) {
  EnvConfig c = Reach();
  c.position_policy = PositionPolicy::kReject;
  auto arm = TestArm(c);
  Env env(arm);
  env.Reset(6);
  const auto before = Snap(env);
  for (const auto& [mode, a] : std::vector<std::pair<ActionMode, std::vector<double>>>{
           {ActionMode::kPosition, {0, 0, 0, 0, 3.5}},
           {ActionMode::kNormalizedPosition, {0, 1.01, 0, 0, 0}}}) {
    try {
      (void)env.Step(mode, a);
      ADD_FAILURE() << ActionModeName(mode) << " accepted an out-of-range target";
    } catch (const StatusError& e) {
      EXPECT_EQ(e.code(), StatusCode::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find("position_policy reject"), std::string::npos)
          << e.what();
    }
    EXPECT_TRUE(before == Snap(env));
  }
  // in-range targets pass; torques keep their own policy (clip)
  EXPECT_FALSE(env.Step(ActionMode::kPosition, {0, 0, 0, 0, M_PI}).action_clipped);
  EXPECT_TRUE(env.Step(ActionMode::kTorque, {0, 1000, 0, 0, 0}).action_clipped);
}

TEST(SimEnvActions, PositionPolicyIsAConfigKey) {
  EXPECT_EQ(ParseEnvConfigYaml("position_policy: reject").position_policy, PositionPolicy::kReject);
  EXPECT_EQ(ParseEnvConfigYaml("").position_policy, PositionPolicy::kClip);
  EnvConfig c;
  c.position_policy = PositionPolicy::kReject;
  EXPECT_EQ(ParseEnvConfigYaml(WriteEnvConfigYaml(c)).position_policy, PositionPolicy::kReject);
  try {
    (void)ParseEnvConfigYaml("position_policy: wrap", "cfg.yaml");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("position_policy must be clip or reject, got 'wrap'"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace armenv::sim
