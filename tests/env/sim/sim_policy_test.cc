// The built-in policies (env/sim/policy.h): names, modes, bounds, determinism per seed, the step
// sequence of pid-steps, and the rollouts acting through them. Then the policy process
// (env/sim/policy_process.h) facing misbehaving policies: hung factories and calls end with one
// error within the timeout, stray bytes in the socket and broken frames are errors, never
// shifted actions.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "env/sim/policy.h"
#include "env/sim/policy_process.h"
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

// the policy process needs Debian's python3 with numpy
bool HavePython() { return std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") == 0; }

// seconds a misbehaving test policy gets before it is killed (they sleep an hour); long enough
// for a well-behaved handshake (Python and numpy starting) on a loaded machine: at 0.5 s the
// slow_call policy's handshake itself timed out under a load of 10 on 2 cores
constexpr double kShortTimeout = 3;
const std::string kMisbehaving =
    testing::SourcePath("tests/testdata/policies/misbehaving_policies.py");

// (policy process, n) => actions for n rows of zero observations, episode r at step 0
std::vector<double> ActOnce(PolicyProcess& p, const ArmModel& arm, int n) {
  std::vector<int> episodes(n), steps(n, 0);
  for (int r = 0; r < n; ++r) episodes[r] = r;
  std::vector<double> obs(static_cast<size_t>(n) * arm.observation_spec().size, 0.0);
  std::vector<double> actions(static_cast<size_t>(n) * arm.nu(), 1.0);
  p.Act(n, episodes.data(), steps.data(), obs.data(), actions.data());
  return actions;
}

// (callable) => the text of the std::runtime_error it throws ("" when it throws none)
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(PolicyProcess, AHungFactoryOrCallEndsWithinTheTimeout) {
  if (!HavePython()) GTEST_SKIP() << "/usr/bin/python3 with numpy missing";
  auto arm = testing::TestArm();
  std::string e =
      ErrorOf([&] { PolicyProcess p(kMisbehaving + ":slow_factory", "", *arm, 0, kShortTimeout); });
  EXPECT_NE(e.find("no answer within 3 s to the handshake"), std::string::npos) << e;
  EXPECT_NE(e.find("--policy-timeout"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  PolicyProcess slow(kMisbehaving + ":slow_call", "", *arm, 0, kShortTimeout);
  e = ErrorOf([&] { ActOnce(slow, *arm, 2); });
  EXPECT_NE(e.find("no answer within 3 s"), std::string::npos) << e;
  EXPECT_NE(e.find("policy call did not return"), std::string::npos) << e;
  // a bad timeout is refused before anything starts
  EXPECT_THROW(PolicyProcess(kMisbehaving + ":zeros", "", *arm, 0, 0), std::invalid_argument);
  EXPECT_THROW(PolicyProcess(kMisbehaving + ":zeros", "", *arm, 0, -1), std::invalid_argument);
  EXPECT_THROW(PolicyProcess(kMisbehaving + ":zeros", "", *arm, 0, std::nan("")),
               std::invalid_argument);
}

TEST(PolicyProcess, StrayBytesInTheSocketAreAnErrorNotShiftedActions) {
  if (!HavePython()) GTEST_SKIP() << "/usr/bin/python3 with numpy missing";
  auto arm = testing::TestArm();
  PolicyProcess good(kMisbehaving + ":zeros", "", *arm, 0);
  for (int k = 0; k < 3; ++k) {
    for (double a : ActOnce(good, *arm, 3)) EXPECT_EQ(a, 0.0);
  }
  // the policy writes 8 bytes into the socket during its call: the reply is refused
  PolicyProcess stray(kMisbehaving + ":stray_bytes", "", *arm, 0);
  const std::string e = ErrorOf([&] { ActOnce(stray, *arm, 2); });
  EXPECT_NE(e.find("malformed reply to request 1"), std::string::npos) << e;
}

TEST(PolicyProcess, AnExceptionInThePolicyIsOneLine) {
  if (!HavePython()) GTEST_SKIP() << "/usr/bin/python3 with numpy missing";
  auto arm = testing::TestArm();
  PolicyProcess p(kMisbehaving + ":raises", "", *arm, 0);
  const std::string e = ErrorOf([&] { ActOnce(p, *arm, 2); });
  EXPECT_NE(e.find("the policy failed: ValueError: no action for you (at misbehaving_policies.py:"),
            std::string::npos)
      << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}

// a host that breaks the framing itself (tests/testdata/policies/fake_policy_host.py)
class FakeHost {
 public:
  FakeHost() {
    setenv("ARMENV_POLICY_HOST",
           testing::SourcePath("tests/testdata/policies/fake_policy_host.py").c_str(), 1);
  }
  ~FakeHost() { unsetenv("ARMENV_POLICY_HOST"); }
};

TEST(PolicyProcess, BrokenFramesAreErrors) {
  if (!HavePython()) GTEST_SKIP() << "/usr/bin/python3 with numpy missing";
  auto arm = testing::TestArm();
  FakeHost fake;
  {
    PolicyProcess good("good", "", *arm, 0);
    for (int k = 0; k < 2; ++k) {
      for (double a : ActOnce(good, *arm, 2)) EXPECT_EQ(a, 0.0);
    }
  }
  {
    // bytes after a good reply: the next request finds them waiting
    PolicyProcess trailing("trailing", "", *arm, 0);
    for (double a : ActOnce(trailing, *arm, 2)) EXPECT_EQ(a, 0.0);
    const std::string e = ErrorOf([&] { ActOnce(trailing, *arm, 2); });
    EXPECT_NE(e.find("3 bytes arrived after it ('xyz')"), std::string::npos) << e;
  }
  {
    PolicyProcess wrong("wrong_sequence", "", *arm, 0);
    const std::string e = ErrorOf([&] { ActOnce(wrong, *arm, 2); });
    EXPECT_NE(e.find("it answers request 7"), std::string::npos) << e;
  }
  {
    PolicyProcess crc("bad_crc", "", *arm, 0);
    const std::string e = ErrorOf([&] { ActOnce(crc, *arm, 2); });
    EXPECT_NE(e.find("CRC-32 does not match"), std::string::npos) << e;
  }
}

// (issue 24) a policy process in a Cartesian mode: its actions have that mode's length, the
// dataset stores them so, and replaying the file gives the same trajectory bit for bit
TEST(PolicyProcess, ACartesianPolicyRollsOutAndReplays) {
  if (!HavePython()) GTEST_SKIP() << "/usr/bin/python3 with numpy missing";
  const std::string policies = testing::SourcePath("tests/testdata/policies/cartesian_policies.py");
  EnvConfig config;
  config.task.name = "reach";
  config.max_episode_steps = 15;
  auto arm = testing::TestArm(config, true);
  auto process = std::make_shared<PolicyProcess>(policies + ":toward_target", "", *arm, 0);
  EXPECT_EQ(process->mode(), ActionMode::kEeDeltaPos);
  RolloutOptions o;
  o.episodes = 3;
  o.envs = 2;
  o.seed = 5;
  o.policy = RolloutPolicy::kExternal;
  o.external = process;
  o.out = ::testing::TempDir() + "/cartesian_" + std::to_string(getpid()) + ".h5";
  const RolloutSummary first = RunRollout(arm, o);
  EXPECT_EQ(first.episodes, 3);
  // replayed from the file: the same observations
  RolloutOptions replay = o;
  replay.external = std::make_shared<ActionFilePolicy>(o.out, arm->nu());
  EXPECT_EQ(replay.external->mode(), ActionMode::kEeDeltaPos);
  replay.out = ::testing::TempDir() + "/cartesian_replay_" + std::to_string(getpid()) + ".h5";
  RunRollout(arm, replay);
  for (int e = 0; e < 3; ++e) {
    ActionMode mode;
    const std::vector<double> a = ReadEpisodeActions(o.out, e, arm->nu(), &mode);
    EXPECT_EQ(mode, ActionMode::kEeDeltaPos);
    EXPECT_EQ(a.size() % 3, 0u);
    EXPECT_EQ(a, ReadEpisodeActions(replay.out, e, arm->nu(), &mode)) << "episode " << e;
  }
  // a mode the arm does not offer is one error naming it
  const std::string e = ErrorOf([&] { PolicyProcess p(policies + ":unknown_mode", "", *arm, 0); });
  EXPECT_NE(e.find("ee_delta_pose mode needs at least 6 actuated joints"), std::string::npos) << e;
}

}  // namespace
}  // namespace armenv::sim
