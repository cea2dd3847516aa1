// The env on the models with a gripper (mjcf/models/*_gripper.xml): the driven finger is one more
// actuated joint (the joint modes gain it), the mimic finger is unactuated and follows its
// equality constraint (also at reset), and the Cartesian modes gain the gripper's opening in
// [-1, 1] (Fetch's fourth action) while their IK moves the arm's joints only.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "env/sim/arm_model.h"
#include "env/sim/env.h"
#include "tests/env/sim/sim_test_util.h"

namespace armenv::sim {
namespace {

using testing::SourcePath;

// a finger commanded open or closed ends within this of the range's end, m
constexpr double kFingerTol = 5e-4;
// the mimic finger follows the driven one to this, m (gripper_mjcf_test measured 3.1e-5 m)
constexpr double kMimicTol = 1e-4;
// a zero Cartesian move holds the tool while the gripper works, m
constexpr double kHoldTol = 5e-3;
// env steps for a finger to open or close fully (1 s at 50 Hz)
constexpr int kMoveSteps = 50;

struct Model {
  const char* name;
  int arm_joints;
};
const Model kModels[] = {{"paper_arm5_gripper", 5}, {"desk_arm6_gripper", 6}};

// (model name, config) => the model with its controllers; gravity compensated (a zero Cartesian
// move then holds the tool without the PD's sag)
EnvConfig Compensated() {
  EnvConfig c;
  c.gravity_compensation = true;
  return c;
}
std::shared_ptr<const ArmModel> Load(const std::string& name,
                                     const EnvConfig& config = Compensated()) {
  return ArmModel::Load(SourcePath("mjcf/models/" + name + ".xml"),
                        SourcePath("mjcf/models/" + name + "_controllers.yaml"), config);
}

int JointId(const ArmModel& arm, const char* name) {
  return mj_name2id(arm.mj(), mjOBJ_JOINT, name);
}
double Qpos(const Env& env, int joint) {
  return env.data()->qpos[env.model().mj()->jnt_qposadr[joint]];
}

TEST(SimGripper, TheDrivenFingerIsOneMoreActuatedJoint) {
  for (const Model& model : kModels) {
    SCOPED_TRACE(model.name);
    const auto arm = Load(model.name);
    ASSERT_EQ(arm->nu(), model.arm_joints + 1);
    const int g = arm->physics().gripper;
    ASSERT_GE(g, 0);
    EXPECT_EQ(arm->joints()[g].name, "gripper_left_finger_joint");
    EXPECT_TRUE(arm->joints()[g].slide);
    EXPECT_EQ(arm->physics().arm_joints(), model.arm_joints);
    // the mimic finger has no actuator
    for (const ActuatedJoint& j : arm->joints()) EXPECT_NE(j.name, "gripper_right_finger_joint");
    // the joint modes: one value per actuated joint, the finger's bounds its range
    const ActionSpec& position = arm->action_spec(ActionMode::kPosition);
    ASSERT_EQ(position.size, model.arm_joints + 1);
    EXPECT_EQ(position.names[g], "gripper_left_finger_joint");
    EXPECT_EQ(position.low[g], arm->joints()[g].range[0]);
    EXPECT_EQ(position.high[g], arm->joints()[g].range[1]);
    EXPECT_EQ(arm->action_spec(ActionMode::kTorque).size, model.arm_joints + 1);
    // the Cartesian modes: one more value, the gripper's opening in [-1, 1]
    for (ActionMode mode : {ActionMode::kEeDeltaPos, ActionMode::kEePos, ActionMode::kEeDeltaCyl}) {
      const ActionSpec& s = arm->action_spec(mode);
      ASSERT_EQ(s.size, 4) << ActionModeName(mode);
      EXPECT_EQ(s.names[3], "gripper");
      EXPECT_EQ(s.low[3], -1.0);
      EXPECT_EQ(s.high[3], 1.0);
      EXPECT_EQ(arm->mode_unavailable(mode), "");
    }
    EXPECT_EQ(arm->action_spec(ActionMode::kEeDeltaPose).size, 7);
    // a pose needs six arm joints: the finger does not count
    EXPECT_EQ(arm->mode_unavailable(ActionMode::kEeDeltaPose).empty(), model.arm_joints >= 6)
        << arm->mode_unavailable(ActionMode::kEeDeltaPose);
    // the OSC modes would leave the finger without position control
    EXPECT_NE(arm->mode_unavailable(ActionMode::kOscPos).find("gripper"), std::string::npos);
  }
  // a model without a gripper is unchanged
  const auto paper = ArmModel::Load(SourcePath("mjcf/models/paper_arm5.xml"), "", {});
  EXPECT_EQ(paper->physics().gripper, -1);
  EXPECT_EQ(paper->action_spec(ActionMode::kEeDeltaPos).size, 3);
}

TEST(SimGripper, CartesianOpeningDrivesBothFingersAndTheIkHoldsTheTool) {
  for (const Model& model : kModels) {
    SCOPED_TRACE(model.name);
    const auto arm = Load(model.name);
    const ActuatedJoint& finger = arm->joints()[arm->physics().gripper];
    const int left = finger.joint_id;
    const int right = JointId(*arm, "gripper_right_finger_joint");
    ASSERT_GE(right, 0);
    Env env(arm);
    env.Reset(3);
    // settle the arm where it starts, the gripper closed
    for (int t = 0; t < kMoveSteps; ++t) (void)env.Step(ActionMode::kEeDeltaPos, {0, 0, 0, -1});
    const int site = arm->site_id();
    const std::vector<double> tool(env.data()->site_xpos + 3 * site,
                                   env.data()->site_xpos + 3 * site + 3);
    // open: both fingers to the top of the range, the tool held
    double worst = 0;
    for (int t = 0; t < kMoveSteps; ++t) {
      (void)env.Step(ActionMode::kEeDeltaPos, {0, 0, 0, 1});
      worst = std::max(worst, std::abs(Qpos(env, left) - Qpos(env, right)));
    }
    EXPECT_NEAR(Qpos(env, left), finger.range[1], kFingerTol);
    EXPECT_NEAR(Qpos(env, right), finger.range[1], kFingerTol);
    double moved = 0;
    for (int i = 0; i < 3; ++i) moved += std::pow(env.data()->site_xpos[3 * site + i] - tool[i], 2);
    EXPECT_LE(std::sqrt(moved), kHoldTol);
    // half open: the middle of the range
    for (int t = 0; t < kMoveSteps; ++t) (void)env.Step(ActionMode::kEeDeltaPos, {0, 0, 0, 0});
    EXPECT_NEAR(Qpos(env, left), 0.5 * (finger.range[0] + finger.range[1]), kFingerTol);
    // closed again
    for (int t = 0; t < kMoveSteps; ++t) {
      (void)env.Step(ActionMode::kEeDeltaPos, {0, 0, 0, -1});
      worst = std::max(worst, std::abs(Qpos(env, left) - Qpos(env, right)));
    }
    EXPECT_NEAR(Qpos(env, left), finger.range[0], kFingerTol);
    EXPECT_NEAR(Qpos(env, right), finger.range[0], kFingerTol);
    EXPECT_LE(worst, kMimicTol);
    std::printf("%s: worst mimic error over the env steps %.3g m\n", model.name, worst);
  }
}

TEST(SimGripper, TheIkMovesTheArmNotTheFinger) {
  const auto arm = Load("desk_arm6_gripper");
  const int g = arm->physics().gripper;
  Env env(arm);
  env.Reset(5);
  const double* tool = env.data()->site_xpos + 3 * arm->site_id();
  const double z0 = tool[2];
  // rise with the gripper half open: the arm moves the tool, the finger stays mid-range
  for (int t = 0; t < 25; ++t) (void)env.Step(ActionMode::kEeDeltaPos, {0, 0, 1, 0});
  EXPECT_GT(tool[2], z0 + 0.05);
  const ActuatedJoint& finger = arm->joints()[g];
  EXPECT_NEAR(Qpos(env, finger.joint_id), 0.5 * (finger.range[0] + finger.range[1]), kFingerTol);
}

// the gripper's motion profile (controller.h, step 0): closing and opening over the whole
// travel, the finger moves no faster than its speed limit (the spec's end_effector.limits.velocity
// through the MJCF; the env config's gripper_speed replaces it) and takes travel / speed to get
// there, as a real gripper does; without the limit the PD slams it across at metres per second
// a finger runs at most this far above its speed limit: the PD tracking the moving target
// overshoots its speed (measured 3.3 % on the paper arm's finger, 11 % on the desk arm's)
constexpr double kSpeedOvershoot = 0.15;
// ... and arrives within this many control steps of travel / speed
constexpr int kArrivalSteps = 3;

TEST(SimGripper, FingersMoveAtTheGripperSpeed) {
  for (const Model& model : kModels) {
    for (double configured : {0.0, 0.05}) {
      SCOPED_TRACE(std::string(model.name) + " gripper_speed " + std::to_string(configured));
      EnvConfig config = Compensated();
      config.gripper_speed = configured;
      const auto arm = Load(model.name, config);
      const ActuatedJoint& finger = arm->joints()[arm->physics().gripper];
      const double speed = arm->controller().gripper_speed;
      if (configured > 0) {
        EXPECT_EQ(speed, configured);
      } else {
        // the spec's limit, through the MJCF's numeric
        const int id =
            mj_name2id(arm->mj(), mjOBJ_NUMERIC, ("armenv_velocity_limit_" + finger.name).c_str());
        ASSERT_GE(id, 0);
        EXPECT_EQ(speed, arm->mj()->numeric_data[arm->mj()->numeric_adr[id]]);
      }
      ASSERT_GT(speed, 0);
      const double travel = finger.range[1] - finger.range[0];
      const double period = arm->config().control_period;
      const int expected = static_cast<int>(std::ceil(travel / speed / period));
      Env env(arm);
      env.Reset(1);
      for (double opening : {1.0, -1.0}) {
        const double end = opening > 0 ? finger.range[1] : finger.range[0];
        double fastest = 0;
        int arrived = -1;
        for (int t = 0; t < expected + 25; ++t) {
          (void)env.Step(ActionMode::kEeDeltaPos, {0, 0, 0, opening});
          fastest = std::max(fastest, std::abs(env.data()->qvel[finger.dof_adr]));
          if (arrived < 0 && std::abs(Qpos(env, finger.joint_id) - end) < kFingerTol)
            arrived = t + 1;
        }
        std::printf(
            "%s: speed limit %g m/s, fastest %.4g m/s, %d steps to %s (travel / speed: %d)\n",
            model.name, speed, fastest, arrived, opening > 0 ? "open" : "close", expected);
        EXPECT_LE(fastest, speed * (1 + kSpeedOvershoot));
        EXPECT_GE(arrived, expected - 1);
        EXPECT_LE(arrived, expected + kArrivalSteps);
      }
    }
  }
}

TEST(SimGripper, TheMimicFingerStartsOnItsConstraint) {
  EnvConfig config = Compensated();
  config.reset_noise = 0.01;
  const auto arm = Load("desk_arm6_gripper", config);
  const int left = arm->joints()[arm->physics().gripper].joint_id;
  const int right = JointId(*arm, "gripper_right_finger_joint");
  Env env(arm);
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    env.Reset(seed);
    EXPECT_EQ(Qpos(env, right), Qpos(env, left)) << seed;
  }
  // a given qpos too
  ResetOptions options;
  options.qpos.assign(arm->nq(), 0.0);
  options.qpos[arm->mj()->jnt_qposadr[left]] = 0.02;
  env.Reset(1, options);
  EXPECT_EQ(Qpos(env, right), 0.02);
}

}  // namespace
}  // namespace armenv::sim

namespace armenv::sim {
namespace {

// the desk arm's PD gains (desk_arm6_gripper_controllers.yaml) hold it: at random poses within
// 0.8 of each joint's range where the arm touches nothing, started 0.05 rad (5 mm) away, after
// kSettleSteps the arm is at rest, its error below kPdSag with the PD alone (the sag g(q)/p the
// YAML's comment aims at) and below kCompensatedError with gravity compensation
constexpr int kSettleSteps = 150;  // 3 s
constexpr double kPdSag = 0.03;    // rad
constexpr double kCompensatedError = 1e-3;
constexpr double kRestSpeed = 1e-3;  // rad/s or m/s

TEST(SimGripper, DeskArmGainsHoldRandomPoses) {
  for (bool compensated : {false, true}) {
    EnvConfig config;
    config.gravity_compensation = compensated;
    const auto arm =
        ArmModel::Load(SourcePath("mjcf/models/desk_arm6_gripper.xml"),
                       SourcePath("mjcf/models/desk_arm6_gripper_controllers.yaml"), config);
    std::mt19937 rng(11);
    double worst_error = 0, worst_speed = 0;
    DataPtr probe = MakeData(arm->mj());
    int trials = 0;
    for (int draw = 0; draw < 100 && trials < 8; ++draw) {
      std::vector<double> pose(arm->nu());
      ResetOptions options;
      options.qpos.assign(arm->nq(), 0.0);
      for (int k = 0; k < arm->nu(); ++k) {
        const ActuatedJoint& j = arm->joints()[k];
        const double mid = 0.5 * (j.range[0] + j.range[1]), half = 0.4 * (j.range[1] - j.range[0]);
        pose[k] = std::uniform_real_distribution<double>(mid - half, mid + half)(rng);
        options.qpos[j.qpos_adr] = pose[k] - (j.slide ? 0.005 : 0.05);
      }
      // a pose in self-contact is no test of the gains
      mj_resetData(arm->mj(), probe.get());
      for (int k = 0; k < arm->nu(); ++k) probe->qpos[arm->joints()[k].qpos_adr] = pose[k];
      probe->qpos[arm->mj()->jnt_qposadr[JointId(*arm, "gripper_right_finger_joint")]] =
          pose[arm->physics().gripper];
      mj_forward(arm->mj(), probe.get());
      if (probe->ncon > 0) continue;
      ++trials;
      Env env(arm);
      env.Reset(1, options);
      for (int t = 0; t < kSettleSteps; ++t) (void)env.Step(ActionMode::kPosition, pose);
      for (int k = 0; k < arm->nu(); ++k) {
        const ActuatedJoint& j = arm->joints()[k];
        worst_error = std::max(worst_error, std::abs(env.data()->qpos[j.qpos_adr] - pose[k]));
        worst_speed = std::max(worst_speed, std::abs(env.data()->qvel[j.dof_adr]));
      }
    }
    std::printf("desk arm, gravity compensation %d: %d poses, worst error %.3g, worst speed %.3g\n",
                compensated, trials, worst_error, worst_speed);
    EXPECT_EQ(trials, 8);
    EXPECT_LE(worst_error, compensated ? kCompensatedError : kPdSag);
    EXPECT_LE(worst_speed, kRestSpeed);
  }
}

}  // namespace
}  // namespace armenv::sim
