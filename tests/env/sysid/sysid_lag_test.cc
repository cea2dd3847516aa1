// The actuator lag fit (env/sysid/lag.h) recovers the env's own actuator model: the paper arm
// run by armenv under random torque commands with a known first-order lag per joint and a
// known action delay (two physics substeps per control step) is fitted back within 5 % on
// every time constant, with the right delay, also with torque-sensor noise; data without a lag
// give none; data without torque commands say why the fit cannot run.
#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <random>
#include <string>

#include "env/sim/arm_model.h"
#include "env/sim/dataset.h"
#include "env/sim/rollout.h"
#include "env/sysid/lag.h"

namespace armenv::sysid {
namespace {

// the recovery tolerance (relative)
constexpr double kRecoveryTol = 0.05;
const std::string kModels = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models";
const std::string kJoints[5] = {"base_link_link_01", "link_01_link_02", "link_02_link_03",
                                "link_03_link_04", "link_04_link_05"};
const double kTau[5] = {0.01, 0.02, 0.03, 0.015, 0.05};  // s
constexpr int kDelay = 2;                                // control steps
// N m: the output error of the exact model (the efforts' round-off through the lag's arithmetic)
constexpr double kRoundOff = 1e-9;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/armenv_" + std::to_string(getpid()) + "_" + name;
}

// (lag?, output) => a 4 s random-torque rollout of the paper arm at 500 Hz (2 substeps of
// 1 ms), recorded; with the lags above and the delay when `lag`
sim::RecordedEpisode RecordRandomTorques(bool lag, const std::string& out) {
  sim::EnvConfig c;
  c.timestep = 0.001;
  c.control_period = 0.002;
  c.task.name = "none";
  c.max_episode_steps = 2000;
  if (lag) {
    c.actuators.lag.given = true;
    for (int k = 0; k < 5; ++k) c.actuators.lag.joints.emplace_back(kJoints[k], kTau[k]);
    c.actuators.action_delay = kDelay;
  }
  auto arm = sim::ArmModel::Load(kModels + "/paper_arm5.xml", "", c);
  sim::RolloutOptions o;
  o.policy = sim::RolloutPolicy::kRandom;
  o.seed = 3;
  o.out = out;
  (void)sim::RunRollout(arm, o);
  return sim::ReadRecordedEpisode(out, 0);
}

void Limits(Eigen::VectorXd* low, Eigen::VectorXd* high) {
  auto arm = sim::ArmModel::Load(kModels + "/paper_arm5.xml", "", sim::EnvConfig());
  const sim::ActionSpec& a = arm->action_spec(sim::ActionMode::kTorque);
  *low = Eigen::Map<const Eigen::VectorXd>(a.low.data(), 5);
  *high = Eigen::Map<const Eigen::VectorXd>(a.high.data(), 5);
}

TEST(SysidLag, RecoversTheEnvsLagAndDelay) {
  const sim::RecordedEpisode rec = RecordRandomTorques(true, TempPath("lag.h5"));
  Eigen::VectorXd low, high;
  Limits(&low, &high);
  Eigen::MatrixXd commands, efforts;
  ASSERT_EQ(LagDataFromEpisode(rec, 5, low, high, &commands, &efforts), "");
  ASSERT_EQ(commands.rows(), 2000);
  const LagFit fit = FitActuatorLag(commands, efforts, 0.002, low, high);
  EXPECT_EQ(fit.delay, kDelay);
  for (int k = 0; k < 5; ++k) {
    const JointLag& j = fit.joints[k];
    std::printf(
        "joint %d: tau %.6g s (truth %g) +- %.3g, own delay %d, residual %.3g N m "
        "(no lag %.3g)\n",
        k, j.tau, kTau[k], j.tau_se, j.best_delay, j.residual_rms, j.no_lag_rms);
    EXPECT_NEAR(j.tau, kTau[k], kRecoveryTol * kTau[k]) << k;
    EXPECT_TRUE(j.identified) << k;
    EXPECT_EQ(j.best_delay, kDelay) << k;
    EXPECT_LT(j.residual_rms, 1e-3 * j.no_lag_rms) << k;
  }
  // with white torque-sensor noise of 1 % of each effort limit: still within 5 %, the truth
  // within 4 standard errors
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd noisy = efforts;
  for (int t = 0; t < noisy.rows(); ++t) {
    for (int k = 0; k < 5; ++k) noisy(t, k) += 0.01 * high[k] * normal(rng);
  }
  const LagFit n = FitActuatorLag(commands, noisy, 0.002, low, high);
  EXPECT_EQ(n.delay, kDelay);
  for (int k = 0; k < 5; ++k) {
    const JointLag& j = n.joints[k];
    std::printf("noisy joint %d: tau %.6g s +- %.3g\n", k, j.tau, j.tau_se);
    EXPECT_NEAR(j.tau, kTau[k], kRecoveryTol * kTau[k]) << k;
    EXPECT_LT(std::abs(j.tau - kTau[k]), 4 * j.tau_se) << k;
    EXPECT_GT(j.tau_se, 0) << k;
  }
}

TEST(SysidLag, NoLagGivesNone) {
  const sim::RecordedEpisode rec = RecordRandomTorques(false, TempPath("nolag.h5"));
  Eigen::VectorXd low, high;
  Limits(&low, &high);
  Eigen::MatrixXd commands, efforts;
  ASSERT_EQ(LagDataFromEpisode(rec, 5, low, high, &commands, &efforts), "");
  const LagFit fit = FitActuatorLag(commands, efforts, 0.002, low, high);
  EXPECT_EQ(fit.delay, 0);
  for (const JointLag& j : fit.joints) {
    EXPECT_EQ(j.tau, 0);
    EXPECT_FALSE(j.identified);
    EXPECT_LT(j.residual_rms, kRoundOff);
  }
}

TEST(SysidLag, DataWithoutTorqueCommandsSayWhy) {
  sim::RecordedEpisode rec = RecordRandomTorques(false, TempPath("nolag2.h5"));
  Eigen::VectorXd low, high;
  Limits(&low, &high);
  Eigen::MatrixXd c, e;
  sim::RecordedEpisode position = rec;
  position.action_mode = "position";
  EXPECT_NE(LagDataFromEpisode(position, 5, low, high, &c, &e).find("position actions"),
            std::string::npos);
  // normalized_torque actions map onto the effort limits: the same commands
  Eigen::MatrixXd torques, normalized_torques;
  ASSERT_EQ(LagDataFromEpisode(rec, 5, low, high, &torques, &e), "");
  sim::RecordedEpisode normalized = rec;
  normalized.action_mode = "normalized_torque";
  for (size_t i = 0; i < normalized.actions.size(); ++i) {
    const int k = static_cast<int>(i % 5);
    normalized.actions[i] = 2 * (rec.actions[i] - low[k]) / (high[k] - low[k]) - 1;
  }
  ASSERT_EQ(LagDataFromEpisode(normalized, 5, low, high, &normalized_torques, &e), "");
  EXPECT_LT((normalized_torques - torques).cwiseAbs().maxCoeff(), kRoundOff * high.maxCoeff());
  sim::RecordedEpisode stream = rec;
  stream.actions.clear();
  stream.nu = 0;
  EXPECT_NE(LagDataFromEpisode(stream, 5, low, high, &c, &e).find("no commands"),
            std::string::npos);
  // bad input to the fit itself: one line naming the step and joint
  Eigen::MatrixXd commands = Eigen::MatrixXd::Zero(30, 5), efforts = commands;
  efforts(4, 3) = std::nan("");
  try {
    (void)FitActuatorLag(commands, efforts, 0.002, low, high);
    FAIL() << "a NaN effort was accepted";
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("step 4: the effort of joint 3"), std::string::npos)
        << ex.what();
  }
  EXPECT_THROW((void)FitActuatorLag(commands.topRows(5), efforts.topRows(5), 0.002, low, high),
               std::invalid_argument);
}

}  // namespace
}  // namespace armenv::sysid
