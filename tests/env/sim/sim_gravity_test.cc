// EnvConfig::gravity_compensation: position mode adds MuJoCo's bias force to each joint's PID.
// Checked against the closed form of a PD at rest (error = g(q) / p without the feed-forward)
// and against qfrc_bias of an independent mjData at the same pose (= g(q) when at rest).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>

#include "env/sim/env_config.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

const std::string kPaperArm = testing::SourcePath("mjcf/models/paper_arm5.xml");
const std::string kPaperYaml = testing::SourcePath("mjcf/models/paper_arm5_controllers.yaml");

// steps to hold a pose before measuring (10 s at 50 Hz: joint 1's PD, the slowest at zeta ~ 0.25,
// has settled)
constexpr int kHoldSteps = 500;
// with the feed-forward a PD holds its target: joint error at rest, rad
constexpr double kHoldTolerance = 1e-3;
// at rest the effort equals the gravity force, relative to the joint's effort limit
constexpr double kBiasTolerance = 1e-3;
// without it the PD sags to error = g(q) / p: relative agreement with the closed form
constexpr double kSagRelativeTolerance = 0.05;
// poses whose gravity force needs more than this fraction of an effort limit are not drawn
// (the PD alone could not hold them below the clamp)
constexpr double kHoldableFraction = 0.8;

// (model, qpos) => MuJoCo's gravity force at rest (qfrc_bias with qvel = 0), on its own mjData
std::vector<double> GravityAt(const ArmModel& arm, const std::vector<double>& q) {
  const mjModel* m = arm.mj();
  DataPtr d = MakeData(m);
  std::copy(q.begin(), q.end(), d->qpos);
  mj_forward(m, d.get());
  return std::vector<double>(d->qfrc_bias, d->qfrc_bias + m->nv);
}

struct Hold {
  std::vector<double> q;       // final actuated-joint positions
  std::vector<double> effort;  // final applied efforts
  double max_speed = 0;        // final max |qvel|
};

// start this far from the pose on every joint, rad: the controller has to get there
constexpr double kStartOffset = 0.05;

// (model, pose) => the env reset near `pose` and commanded to it for kHoldSteps
Hold HoldPose(const std::shared_ptr<const ArmModel>& arm, const std::vector<double>& pose) {
  Env env(arm);
  ResetOptions options;
  options.qpos = pose;
  for (double& q : options.qpos) q -= kStartOffset;
  env.Reset(1, options);
  for (int t = 0; t < kHoldSteps; ++t) (void)env.Step(ActionMode::kPosition, pose);
  Hold h;
  const mjData* d = env.data();
  for (const ActuatedJoint& j : arm->joints()) {
    h.q.push_back(d->qpos[j.qpos_adr]);
    h.max_speed = std::max(h.max_speed, std::abs(d->qvel[j.dof_adr]));
  }
  h.effort.assign(env.effort(), env.effort() + arm->nu());
  return h;
}

// (model, count, seed) => poses inside the joint ranges whose gravity force stays below
// kHoldableFraction of every effort limit
std::vector<std::vector<double>> HoldablePoses(const ArmModel& arm, int count, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::vector<double>> poses;
  for (int tries = 0; tries < 1000 && static_cast<int>(poses.size()) < count; ++tries) {
    std::vector<double> q(arm.nq(), 0.0);
    for (const ActuatedJoint& j : arm.joints()) {
      // a pose doubles as the action below: actuator k drives qpos k on these arms
      EXPECT_EQ(j.qpos_adr, j.actuator_id) << j.name;
      const double lo = j.limited ? j.range[0] : -M_PI, hi = j.limited ? j.range[1] : M_PI;
      // keep clear of the range ends: MuJoCo's soft limits push back there
      q[j.qpos_adr] = lo + 0.1 + (hi - lo - 0.2) * u(rng);
    }
    const std::vector<double> g = GravityAt(arm, q);
    bool holdable = true;
    for (const ActuatedJoint& j : arm.joints()) {
      holdable &= std::abs(g[j.dof_adr]) < kHoldableFraction * j.effort_high;
    }
    if (holdable) poses.push_back(q);
  }
  EXPECT_EQ(static_cast<int>(poses.size()), count) << "too few holdable poses";
  return poses;
}

bool HavePaperArm() { return std::ifstream(kPaperArm).good(); }

TEST(SimGravityCompensation, ConfigKeyReadsWritesAndDefaultsOff) {
  EXPECT_FALSE(EnvConfig().gravity_compensation);
  const EnvConfig on = ParseEnvConfigYaml("gravity_compensation: true\n");
  EXPECT_TRUE(on.gravity_compensation);
  EXPECT_TRUE(ParseEnvConfigYaml(WriteEnvConfigYaml(on)).gravity_compensation);
  // off is not written: the config text of every existing setup is unchanged
  EXPECT_EQ(WriteEnvConfigYaml(EnvConfig()).find("gravity_compensation"), std::string::npos);
  EXPECT_FALSE(ParseEnvConfigYaml(WriteEnvConfigYaml(EnvConfig())).gravity_compensation);
  try {
    (void)ParseEnvConfigYaml("timestep: 0.001\ngravity_compensation: maybe\n", "c.yaml");
    FAIL() << "a non-boolean value was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("c.yaml:2: gravity_compensation must be true or false"),
              std::string::npos)
        << e.what();
  }
}

TEST(SimGravityCompensation, TorqueModeIsUnchanged) {
  EnvConfig off, on;
  on.gravity_compensation = true;
  Env a(testing::TestArm(off, true)), b(testing::TestArm(on, true));
  a.Reset(3);
  b.Reset(3);
  for (int t = 0; t < 50; ++t) {
    const std::vector<double> torque = {2.0 * std::sin(0.1 * t), -1.0, 0.5, 0.3, 0.0};
    (void)a.Step(ActionMode::kTorque, torque);
    (void)b.Step(ActionMode::kTorque, torque);
  }
  EXPECT_TRUE(testing::Snap(a) == testing::Snap(b));
}

TEST(SimGravityCompensation, EffortStaysWithinTheLimits) {
  EnvConfig on;
  on.gravity_compensation = true;
  auto arm = testing::TestArm(on, true);
  Env env(arm);
  env.Reset(2);
  // far targets saturate the PD; the feed-forward must not push the effort past the clamp
  for (int t = 0; t < 50; ++t) {
    (void)env.Step(ActionMode::kPosition, {3.0, 1.5, -2.0, 2.0, 1.0});
    for (int k = 0; k < arm->nu(); ++k) {
      ASSERT_LE(env.effort()[k], arm->joints()[k].effort_high) << "joint " << k;
      ASSERT_GE(env.effort()[k], arm->joints()[k].effort_low) << "joint " << k;
    }
  }
}

// the paper arm with Table 6 (PD): with the feed-forward it holds random poses, without it it
// sags by the closed form g(q) / p
TEST(SimGravityCompensation, PaperArmHoldsPosesThatThePdAloneSagsFrom) {
  ASSERT_TRUE(HavePaperArm()) << kPaperArm << " is committed: missing means a broken checkout";
  EnvConfig off, on;
  on.gravity_compensation = true;
  auto pd = ArmModel::Load(kPaperArm, kPaperYaml, off);
  auto gc = ArmModel::Load(kPaperArm, kPaperYaml, on);
  double worst_sag = 0, worst_hold = 0;
  for (const std::vector<double>& pose : HoldablePoses(*pd, 6, 12)) {
    const Hold held = HoldPose(gc, pose);
    const Hold sagged = HoldPose(pd, pose);
    for (const ActuatedJoint& j : pd->joints()) {
      const int k = j.actuator_id;
      const double hold_error = std::abs(held.q[k] - pose[j.qpos_adr]);
      worst_hold = std::max(worst_hold, hold_error);
      EXPECT_LT(hold_error, kHoldTolerance) << j.name;
      // at rest the effort is the PD's p x error plus the gravity force at the pose held (an
      // independent mjData)
      const std::vector<double> q_held = [&] {
        std::vector<double> q(pose);
        for (const ActuatedJoint& i : gc->joints()) q[i.qpos_adr] = held.q[i.actuator_id];
        return q;
      }();
      const double g = GravityAt(*gc, q_held)[j.dof_adr];
      const double p_term = pd->controller().gains[k].p * (pose[j.qpos_adr] - held.q[k]);
      EXPECT_NEAR(held.effort[k] - p_term, g, kBiasTolerance * j.effort_high) << j.name;
      // the PD alone: p * error balances gravity at the sagged pose (closed form of a PD at rest)
      std::vector<double> q_sag(pose);
      for (const ActuatedJoint& i : pd->joints()) q_sag[i.qpos_adr] = sagged.q[i.actuator_id];
      const double g_sag = GravityAt(*pd, q_sag)[j.dof_adr];
      const double sag = pose[j.qpos_adr] - sagged.q[k];
      worst_sag = std::max(worst_sag, std::abs(sag));
      if (std::abs(g_sag) > 1.0) {
        EXPECT_NEAR(sag, g_sag / pd->controller().gains[k].p,
                    kSagRelativeTolerance * std::abs(g_sag / pd->controller().gains[k].p))
            << j.name;
      }
    }
    EXPECT_LT(held.max_speed, 1e-2);
  }
  // the feed-forward removes the sag, and the sag is large enough to matter for reach
  EXPECT_GT(worst_sag, 0.05);
  EXPECT_LT(worst_hold, worst_sag / 50);
  std::printf(
      "paper arm, 6 poses: worst PD sag %.4f rad, worst hold error with gravity "
      "compensation %.2e rad\n",
      worst_sag, worst_hold);
}

}  // namespace
}  // namespace armenv::sim
