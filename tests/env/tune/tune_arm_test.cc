// Tuning on MuJoCo arms through env/sim: the hold torque keeps the operating point (MuJoCo's
// gravity, independently), the Ziegler-Nichols step method and the refinement on every joint give
// stable, settling loops, the ultimate-gain method refuses a rigid joint with a reason and finds
// Ku, Tu behind an actuator lag (with stable Table 4 gains), and the
// response curves record every joint with the jolts of the others.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "env/sim/rollout.h"
#include "env/tune/arm_plant.h"
#include "env/tune/curves.h"
#include "env/tune/tuner.h"
#include "mjcf/controllers/ros_controllers.h"

namespace armenv::tune {
namespace {

// the hold torque is MuJoCo's own bias force: the arm stays put up to integration round-off
constexpr double kHoldDrift = 1e-9;  // rad over 0.5 s
// a neighbour of a moving joint moves visibly (the paper's "jolts"), here at least this much
constexpr double kJolt = 1e-4;  // rad
// refinement targets used on the paper arm (docs/tuning.md)
constexpr double kTargetOvershoot = 0.05;
// zn-ultimate: the CLI's default actuator lag, and records long enough for joint 1 to settle
constexpr double kActuatorLag = 0.02;  // s
constexpr double kRecord = 8;          // s

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::string kTestArm = std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/env_arm5.xml";
const std::string kPaperArm = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.xml";
const std::string kPaperGains =
    std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5_controllers.yaml";

bool HavePaperArm() { return std::ifstream(kPaperArm).good(); }

TEST(TuneArm, HoldTorqueKeepsTheOperatingPoint) {
  const ControllersConfig start = StartingControllers(kTestArm, "");
  ArmPlantOptions o;
  o.operating_point = {0.3, 0.4, -0.5, 0.6, 0.1};  // a pose where gravity acts on 2-4
  for (const auto& c : start.position_controllers) {
    ArmPlant plant(Read(kTestArm), kTestArm, start, {}, c.joint, o);
    const Response r = plant.OpenLoopStep(0, 0.5);
    ASSERT_FALSE(r.diverged);
    for (double y : r.output) ASSERT_NEAR(y, plant.OperatingPoint(), kHoldDrift) << c.joint;
  }
}

TEST(TuneArm, UnknownJointAndBadOperatingPointAreErrors) {
  const ControllersConfig start = StartingControllers(kTestArm, "");
  EXPECT_THROW(ArmPlant(Read(kTestArm), kTestArm, start, {}, "no_such_joint", {}),
               std::invalid_argument);
  ArmPlantOptions o;
  o.operating_point = {0, 0};
  EXPECT_THROW(ArmPlant(Read(kTestArm), kTestArm, start, {}, "joint2", o), std::invalid_argument);
}

TEST(TuneArm, CurvesRecordEveryJointAndTheJolts) {
  const ControllersConfig gains = StartingControllers(kTestArm, "");
  sim::EnvConfig config;
  auto arm = sim::ArmModel::Load(kTestArm, "", config);
  const auto steps = sim::DefaultStepSequence(*arm);
  const auto curves =
      RecordCurves(Read(kTestArm), kTestArm, WriteControllersYaml(gains), config, steps, 2.5);
  ASSERT_EQ(curves.size(), 5u);
  const double t_step = steps[0].time;  // joint 4 moves first (Chart 4)
  for (size_t j = 0; j < curves.size(); ++j) {
    const JointCurve& c = curves[j];
    ASSERT_EQ(c.time.size(), 2500u);
    double before = 0, moved = 0;
    for (size_t k = 0; k < c.time.size(); ++k) {
      // the PID error is target - position (limited joints; joint5's shortest angle is the same
      // here), and the effort stays within the actuator range
      EXPECT_NEAR(c.error[k], c.command[k] - c.position[k], 1e-12);
      EXPECT_LE(std::abs(c.control[k]), arm->joints()[j].effort_high + 1e-12);
      if (c.time[k] <= t_step) before = c.position[k];
      if (c.time[k] > t_step && c.time[k] < t_step + 0.5) {
        moved = std::max(moved, std::abs(c.position[k] - before));
      }
    }
    // the pitch joints 2 and 3 share joint 4's plane and are jolted by its step; the yaw and
    // roll joints 1 and 5 of this upright arm are not, by symmetry (the paper's joint 5 remark)
    if (j == 1 || j == 2) {
      EXPECT_GT(moved, kJolt) << c.joint << " does not feel joint 4's step";
    } else if (j == 0 || j == 4) {
      EXPECT_LT(moved, kJolt) << c.joint;
    }
  }
  EXPECT_EQ(curves[3].command.back(), steps[0].q[3]);
}

TEST(TuneArm, PaperArmZieglerNicholsStepIsStableOnEveryJoint) {
  ASSERT_TRUE(HavePaperArm()) << kPaperArm << " is committed: missing means a broken checkout";
  const ControllersConfig start = StartingControllers(kPaperArm, kPaperGains);
  const std::string xml = Read(kPaperArm);
  for (const auto& c : start.position_controllers) {
    TuneOptions o;
    o.method = TuneMethod::kZnStep;
    o.duration = 10;
    o.inner_damping = c.pid.d;
    ArmPlantOptions po;
    po.inner_damping = c.pid.d;
    ArmPlant plant(xml, kPaperArm, start, {}, c.joint, po);
    const JointTuning t = TuneJoint(plant, ToLoopGains(c.pid), o);
    EXPECT_GT(t.curve.delay, 0) << c.joint;
    EXPECT_GT(t.tuned.p, 0);
    EXPECT_EQ(t.tuned.i_clamp, plant.EffortLimit());
    EXPECT_TRUE(t.tuned_stable) << c.joint;
    EXPECT_FALSE(t.tuned_growth_per_period > 0) << c.joint;
  }
}

TEST(TuneArm, PaperArmRefinedGainsAreStableAndDoNotOscillate) {
  ASSERT_TRUE(HavePaperArm()) << kPaperArm << " is committed: missing means a broken checkout";
  const ControllersConfig start = StartingControllers(kPaperArm, kPaperGains);
  const std::string xml = Read(kPaperArm);
  for (const auto& c : start.position_controllers) {
    TuneOptions o;
    o.method = TuneMethod::kRefine;
    o.targets.overshoot = kTargetOvershoot;
    ArmPlant plant(xml, kPaperArm, start, {}, c.joint, {});
    const JointTuning t = TuneJoint(plant, ToLoopGains(c.pid), o);
    EXPECT_TRUE(t.refine.met) << c.joint;
    // re-measured on a longer record: settled, no overshoot beyond the target, no oscillation
    const LoopCheck check = CheckLoop(plant, t.tuned, o.amplitude, 8);
    ASSERT_TRUE(check.metrics.valid) << c.joint;
    EXPECT_TRUE(check.stable) << c.joint;
    EXPECT_TRUE(check.metrics.settled) << c.joint;
    EXPECT_LE(check.metrics.overshoot, kTargetOvershoot) << c.joint;
    EXPECT_LE(std::abs(check.metrics.relative_static_error), o.targets.static_error) << c.joint;
  }
}

TEST(TuneArm, PaperArmHasNoUltimateGainWithoutActuatorLag) {
  ASSERT_TRUE(HavePaperArm()) << kPaperArm << " is committed: missing means a broken checkout";
  // a rigid joint without actuator lag: P-only never loses stability before the integrator does
  const ControllersConfig start = StartingControllers(kPaperArm, kPaperGains);
  const auto& c = start.position_controllers[3];
  TuneOptions o;
  o.method = TuneMethod::kZnUltimate;
  o.inner_damping = c.pid.d;
  o.actuator_lag = 0;
  o.ultimate.kp_start = c.pid.p / 100;
  o.ultimate.kp_max = c.pid.p * 1e5;
  o.ultimate.duration = 2;
  o.ultimate.max_duration = 4;
  ArmPlant plant(Read(kPaperArm), kPaperArm, start, {}, c.joint, {});
  EXPECT_THROW((void)TuneJoint(plant, ToLoopGains(c.pid), o), TuneError);
}

TEST(TuneArm, PaperArmUltimateGainWithActuatorLagGivesStableTable4Gains) {
  ASSERT_TRUE(HavePaperArm()) << kPaperArm << " is committed: missing means a broken checkout";
  const ControllersConfig start = StartingControllers(kPaperArm, kPaperGains);
  const std::string xml = Read(kPaperArm);
  for (const auto& c : start.position_controllers) {
    // as `armenv tune --method zn-ultimate` runs it (tools/armenv/tune_cmd.cc)
    TuneOptions o;
    o.method = TuneMethod::kZnUltimate;
    o.duration = kRecord;
    o.inner_damping = c.pid.d;
    o.actuator_lag = kActuatorLag;
    o.ultimate.kp_start = c.pid.p;
    o.ultimate.kp_max = c.pid.p * 1e5;
    o.ultimate.duration = 4;
    o.ultimate.max_duration = 16;
    ArmPlantOptions po;
    po.inner_damping = c.pid.d;
    po.actuator_lag = kActuatorLag;
    ArmPlant plant(xml, kPaperArm, start, {}, c.joint, po);
    const JointTuning t = TuneJoint(plant, ToLoopGains(c.pid), o);
    EXPECT_TRUE(std::isfinite(t.ultimate.ku) && t.ultimate.ku > 0) << c.joint;
    EXPECT_TRUE(std::isfinite(t.ultimate.tu) && t.ultimate.tu > 0) << c.joint;
    EXPECT_GE(t.ultimate.period_in_samples, o.min_period_samples) << c.joint;
    // Table 4's PID: Kp = 0.6 Ku, Ti = Tu / 2, Td = Tu / 8, d = D + Kp Td
    EXPECT_DOUBLE_EQ(t.tuned.p, 0.6 * t.ultimate.ku) << c.joint;
    EXPECT_DOUBLE_EQ(t.tuned.i, 0.6 * t.ultimate.ku / (0.5 * t.ultimate.tu)) << c.joint;
    EXPECT_DOUBLE_EQ(t.tuned.d, c.pid.d + 0.6 * t.ultimate.ku * t.ultimate.tu / 8) << c.joint;
    // stable and not oscillating behind the lag it was tuned for ...
    EXPECT_TRUE(t.tuned_stable) << c.joint;
    EXPECT_FALSE(t.tuned_growth_per_period > 0) << c.joint;
    // ... and in armenv's env as the YAML runs there, without a lag
    ArmPlant unlagged(xml, kPaperArm, start, {}, c.joint, {});
    const LoopCheck check = CheckLoop(unlagged, t.tuned, o.amplitude, kRecord);
    EXPECT_TRUE(check.stable) << c.joint;
    EXPECT_FALSE(check.growth_per_period > 0) << c.joint;
  }
}

}  // namespace
}  // namespace armenv::tune
