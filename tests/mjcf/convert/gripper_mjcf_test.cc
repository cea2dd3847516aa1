// The models with a gripper (mjcf/models/paper_arm5_gripper.xml, desk_arm6_gripper.xml): exactly
// what scripts/regen_models.sh makes (freshness); one motor on the driven finger and a joint
// equality for its mimic; the gripper action controller's gains and max effort; physics equal to
// MuJoCo's own reading of the URDF; and, run in MuJoCo under PD control with the controllers
// YAML's gains, a gripper that opens to its stroke and closes with both fingers moving together,
// the tool site staying between the pads.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "mjcf/controllers/ros_controllers.h"
#include "mjcf/model/spec.h"
#include "tests/mjcf/convert/convert_test_util.h"

namespace armenv::convert {
namespace {

namespace fs = std::filesystem;

const fs::path kModels = fs::path(ARMENV_SOURCE_DIR) / "mjcf" / "models";
const char* const kGripperModels[] = {"paper_arm5_gripper", "desk_arm6_gripper"};

// the mimic equality holds the fingers together to this, m, at every step of an open or a close
// (MuJoCo's equality constraints are soft: with the converter's mimic solref/solimp, measured
// 1.7e-5 m on the paper arm's 200 N gripper and 3.1e-5 m on the desk arm's 20 N one; with
// MuJoCo's defaults 1.9e-3 and 2.2e-3 m)
constexpr double kMimicTol = 1e-4;
// a finger commanded to its limit ends within this of it, m (the PD's gravity-free coupled DOF
// settles on the target; joint limits are soft)
constexpr double kSettleTol = 5e-4;
// the tool site is the pads' midpoint to this, m (the fingers' mimic error at most)
constexpr double kBetweenTol = kMimicTol;
// simulated time for one open or close, s (the fingers settle within a quarter of it)
constexpr double kMoveTime = 2.0;

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Loaded {
  model::RobotSpec spec;
  ControllersConfig controllers;
  ModelPtr m;
};

Loaded Load(const std::string& name) {
  Loaded l;
  l.spec = model::LoadSpecFile((kModels / (name + ".yaml")).string());
  l.controllers = LoadControllersFile((kModels / (name + "_controllers.yaml")).string());
  l.m = testing::LoadAndRun(ReadFile(kModels / (name + ".xml")));
  return l;
}

TEST(GripperMjcf, IsWhatRegenModelsWrites) {
  for (const std::string name : kGripperModels) {
    SCOPED_TRACE(name);
    const fs::path out =
        fs::path(ARMENV_BINARY_DIR) / (name + "_regen_" + std::to_string(getpid()) + ".xml");
    const std::string cmd = "cd '" + kModels.string() + "' && '" + ARMENV_BINARY_DIR +
                            "/bin/urdf2mjcf' " + name + ".urdf --controllers " + name +
                            "_controllers.yaml --prune-collisions --contact-pairs --quiet -o '" +
                            out.string() + "'";
    const int status = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd;
    const std::string regenerated = ReadFile(out);
    fs::remove(out);
    EXPECT_EQ(ReadFile(kModels / (name + ".xml")), regenerated)
        << "mjcf/models/" << name << ".xml is stale: run scripts/regen_models.sh";
  }
}

TEST(GripperMjcf, OneActuatorOnTheDrivenFingerAndAnEqualityForTheOther) {
  for (const std::string name : kGripperModels) {
    SCOPED_TRACE(name);
    const Loaded l = Load(name);
    const mjModel* m = l.m.get();
    const model::GripperSpec& g = *l.spec.gripper;
    const int arm = static_cast<int>(l.spec.joints.size());
    ASSERT_EQ(m->njnt, arm + 2);
    ASSERT_EQ(m->nu, arm + 1);
    const int left = mj_name2id(m, mjOBJ_JOINT, g.left_joint().c_str());
    const int right = mj_name2id(m, mjOBJ_JOINT, g.right_joint().c_str());
    ASSERT_GE(left, 0);
    ASSERT_GE(right, 0);
    EXPECT_EQ(m->jnt_type[left], mjJNT_SLIDE);
    EXPECT_EQ(m->jnt_type[right], mjJNT_SLIDE);
    for (int j : {left, right}) {
      EXPECT_TRUE(m->jnt_limited[j]);
      EXPECT_EQ(m->jnt_range[2 * j], 0);
      EXPECT_EQ(m->jnt_range[2 * j + 1], g.travel());
    }
    // actuators: the driven finger has one, a motor of ±max_effort; the mimic none
    const int a = mj_name2id(m, mjOBJ_ACTUATOR, g.left_joint().c_str());
    ASSERT_GE(a, 0);
    EXPECT_EQ(m->actuator_trnid[2 * a], left);
    int on_right = 0;
    for (int k = 0; k < m->nu; ++k) on_right += m->actuator_trnid[2 * k] == right;
    EXPECT_EQ(on_right, 0);
    const JointPositionControllerConfig* pc = l.controllers.FindJoint(g.left_joint());
    ASSERT_TRUE(pc);
    EXPECT_TRUE(pc->gripper);
    EXPECT_EQ(pc->max_effort, g.effort);
    EXPECT_TRUE(m->actuator_ctrllimited[a]);
    EXPECT_EQ(m->actuator_ctrlrange[2 * a], -g.effort);
    EXPECT_EQ(m->actuator_ctrlrange[2 * a + 1], g.effort);
    // the equality: right = 0 + 1·left
    ASSERT_EQ(m->neq, 1);
    EXPECT_EQ(m->eq_type[0], mjEQ_JOINT);
    EXPECT_EQ(m->eq_obj1id[0], right);
    EXPECT_EQ(m->eq_obj2id[0], left);
    EXPECT_EQ(m->eq_data[0 * mjNEQDATA + 0], 0);
    EXPECT_EQ(m->eq_data[0 * mjNEQDATA + 1], 1);
    // the gripper controller's gains, as for every arm joint
    const int n = mj_name2id(m, mjOBJ_NUMERIC, ("armenv_pid_" + g.left_joint()).c_str());
    ASSERT_GE(n, 0);
    EXPECT_EQ(m->numeric_data[m->numeric_adr[n]], pc->pid.p);
    EXPECT_EQ(m->numeric_data[m->numeric_adr[n] + 2], pc->pid.d);
    for (const JointPositionControllerConfig& c : l.controllers.position_controllers) {
      EXPECT_GE(mj_name2id(m, mjOBJ_ACTUATOR, c.joint.c_str()), 0) << c.joint;
    }
    EXPECT_GE(mj_name2id(m, mjOBJ_SITE, "tool"), 0);
  }
}

TEST(GripperMjcf, PhysicsMatchesMujocosOwnImportOfTheUrdf) {
  for (const std::string name : kGripperModels) {
    SCOPED_TRACE(name);
    ModelPtr reference = LoadModelFile((kModels / (name + ".urdf")).string());
    ModelPtr ours = LoadModelString(ReadFile(kModels / (name + ".xml")));
    testing::CompareOptions compare;
    compare.per_body = true;
    compare.poses = 10;
    testing::ExpectSamePhysics(reference.get(), ours.get(), compare);
  }
}

// a PD position loop on every actuator at every timestep, ROS's effort controllers without the
// integral: ctrl = clamp(p·(target - q) - d·q̇, ctrlrange) with the MJCF's armenv_pid_ gains
class PdLoop {
 public:
  explicit PdLoop(const mjModel* m) : m_(m), target_(m->nu, 0.0) {
    for (int a = 0; a < m->nu; ++a) {
      const int j = m->actuator_trnid[2 * a];
      const std::string key = std::string("armenv_pid_") + mj_id2name(m, mjOBJ_JOINT, j);
      const int n = mj_name2id(m, mjOBJ_NUMERIC, key.c_str());
      p_.push_back(n >= 0 ? m->numeric_data[m->numeric_adr[n]] : 0);
      d_.push_back(n >= 0 ? m->numeric_data[m->numeric_adr[n] + 2] : 0);
    }
  }
  void SetTarget(int actuator, double q) { target_[actuator] = q; }
  void Step(mjData* d) const {
    for (int a = 0; a < m_->nu; ++a) {
      const int j = m_->actuator_trnid[2 * a];
      const double q = d->qpos[m_->jnt_qposadr[j]], v = d->qvel[m_->jnt_dofadr[j]];
      const double u = p_[a] * (target_[a] - q) - d_[a] * v;
      d->ctrl[a] = std::clamp(u, m_->actuator_ctrlrange[2 * a], m_->actuator_ctrlrange[2 * a + 1]);
    }
    mj_step(m_, d);
  }

 private:
  const mjModel* m_;
  std::vector<double> target_, p_, d_;
};

TEST(GripperMjcf, OpensToTheStrokeAndClosesSymmetricallyWithTheToolBetweenThePads) {
  for (const std::string name : kGripperModels) {
    SCOPED_TRACE(name);
    const Loaded l = Load(name);
    const mjModel* m = l.m.get();
    const model::GripperSpec& g = *l.spec.gripper;
    const int left = mj_name2id(m, mjOBJ_JOINT, g.left_joint().c_str());
    const int right = mj_name2id(m, mjOBJ_JOINT, g.right_joint().c_str());
    const int a = mj_name2id(m, mjOBJ_ACTUATOR, g.left_joint().c_str());
    const int site = mj_name2id(m, mjOBJ_SITE, "tool");
    // the pads: each finger's second collision geom
    const int pad_l = mj_name2id(m, mjOBJ_GEOM, (g.left_link() + "_collision_1").c_str());
    const int pad_r = mj_name2id(m, mjOBJ_GEOM, (g.right_link() + "_collision_1").c_str());
    ASSERT_GE(pad_l, 0);
    ASSERT_GE(pad_r, 0);
    DataPtr d = MakeData(m);
    mj_forward(m, d.get());
    PdLoop pd(m);
    auto ql = [&] { return d->qpos[m->jnt_qposadr[left]]; };
    auto qr = [&] { return d->qpos[m->jnt_qposadr[right]]; };

    // (finger target) => the worst mimic error over the move; the arm holds q = 0 meanwhile
    auto move = [&](double target) {
      pd.SetTarget(a, target);
      double worst = 0;
      const int steps = static_cast<int>(std::lround(kMoveTime / m->opt.timestep));
      for (int s = 0; s < steps; ++s) {
        pd.Step(d.get());
        worst = std::max(worst, std::abs(qr() - ql()));
      }
      return worst;
    };
    // (state) => the tool site's distance from the pads' midpoint, and the pads' gap along the
    // site's y axis (their centres, less a pad's thickness: the gap between their faces)
    auto between = [&](double* gap) {
      const mjtNum* xl = d->geom_xpos + 3 * pad_l;
      const mjtNum* xr = d->geom_xpos + 3 * pad_r;
      const mjtNum* xs = d->site_xpos + 3 * site;
      const mjtNum* rs = d->site_xmat + 9 * site;
      double off = 0, along = 0;
      for (int i = 0; i < 3; ++i) {
        off += std::pow((xl[i] + xr[i]) / 2 - xs[i], 2);
        along += (xl[i] - xr[i]) * rs[3 * i + 1];  // the site's y axis is column 1 of xmat
      }
      *gap = along - g.pad.y();
      return std::sqrt(off);
    };

    // open: both fingers to the travel, the pads a stroke apart
    const double open_mimic = move(g.travel());
    EXPECT_LE(open_mimic, kMimicTol);
    EXPECT_NEAR(ql(), g.travel(), kSettleTol);
    EXPECT_NEAR(qr(), g.travel(), kSettleTol);
    double gap = 0;
    EXPECT_LE(between(&gap), kBetweenTol);
    EXPECT_NEAR(gap, g.stroke, 2 * kSettleTol);

    // close: both back to 0, the pads at the closed gap
    const double close_mimic = move(0);
    EXPECT_LE(close_mimic, kMimicTol);
    EXPECT_NEAR(ql(), 0, kSettleTol);
    EXPECT_NEAR(qr(), 0, kSettleTol);
    EXPECT_LE(between(&gap), kBetweenTol);
    EXPECT_NEAR(gap, g.closed_gap, 2 * kSettleTol);
    std::printf("%s: worst mimic error open %.3g m, close %.3g m\n", name.c_str(), open_mimic,
                close_mimic);
  }
}

// the squeeze on a held object: the driven finger's effort E goes into the coupled opening, and
// both pads press the object with E/2 each (the constraint carries half to the mimic finger).
// Measured to this relative tolerance (soft contacts and constraint, at rest after kSqueezeTime)
constexpr double kSqueezeRelTol = 0.02;
constexpr double kSqueezeTime = 1.0;  // s
constexpr double kApproach = 5e-4;    // m
// how deep a squeezing pad sinks into the box under MuJoCo's default contact softness, m
// (measured 0.84 mm on the paper arm's gripper at 100 N a pad and 1.2 mm on the desk arm's at
// 10 N: the grasp settings, item 4, are to bring it under 1 mm)
constexpr double kSqueezeDepthTol = 2e-3;

TEST(GripperMjcf, ClosedOnABoxThePadsSqueezeWithHalfTheEffortEach) {
  for (const std::string name : kGripperModels) {
    SCOPED_TRACE(name);
    const Loaded l = Load(name);
    const model::GripperSpec& g = *l.spec.gripper;
    // where the grip point is at rest: a fixed box there, half the stroke wide across the jaw
    mjData* d0 = mj_makeData(l.m.get());
    mj_forward(l.m.get(), d0);
    const int site0 = mj_name2id(l.m.get(), mjOBJ_SITE, "tool");
    double quat[4];
    mju_mat2Quat(quat, d0->site_xmat + 9 * site0);
    const double* at = d0->site_xpos + 3 * site0;
    const double half[3] = {g.pad.x() / 4, g.stroke / 4, g.pad.z() / 4};
    char body[512];
    std::snprintf(
        body, sizeof(body),
        "<worldbody><body name=\"box\" pos=\"%.17g %.17g %.17g\" quat=\"%.17g %.17g %.17g "
        "%.17g\"><geom name=\"box\" type=\"box\" size=\"%.17g %.17g %.17g\"/></body>",
        at[0], at[1], at[2], quat[0], quat[1], quat[2], quat[3], half[0], half[1], half[2]);
    mj_deleteData(d0);
    std::string xml = ReadFile(kModels / (name + ".xml"));
    xml.replace(xml.find("<worldbody>"), 11, body);
    const std::string pairs = "<contact><pair geom1=\"" + g.left_link() +
                              "_collision_1\" geom2=\"box\"/><pair geom1=\"" + g.right_link() +
                              "_collision_1\" geom2=\"box\"/>";
    xml.replace(xml.find("<contact>"), 9, pairs);
    ModelPtr model = LoadModelString(xml);
    mjModel* m = model.get();
    m->opt.gravity[2] = 0;  // the arm at rest without a controller
    const int left = mj_name2id(m, mjOBJ_JOINT, g.left_joint().c_str());
    const int right = mj_name2id(m, mjOBJ_JOINT, g.right_joint().c_str());
    const int a = mj_name2id(m, mjOBJ_ACTUATOR, g.left_joint().c_str());
    const int pad_l = mj_name2id(m, mjOBJ_GEOM, (g.left_link() + "_collision_1").c_str());
    const int pad_r = mj_name2id(m, mjOBJ_GEOM, (g.right_link() + "_collision_1").c_str());
    // the pads kApproach from the box, then closed with the full effort (from fully open, the
    // full effort slams the fingers in at metres per second: the desk gripper's pads then
    // tunnelled through the 4 cm box; MuJoCo does not enforce the URDF velocity limit)
    const double touch = half[1] - g.closed_gap / 2;
    DataPtr d = MakeData(m);
    d->qpos[m->jnt_qposadr[left]] = touch + kApproach;
    d->qpos[m->jnt_qposadr[right]] = touch + kApproach;
    d->ctrl[a] = -g.effort;
    const int steps = static_cast<int>(std::lround(kSqueezeTime / m->opt.timestep));
    for (int s = 0; s < steps; ++s) mj_step(m, d.get());
    double squeeze[2] = {0, 0};
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& con = d->contact[c];
      double f[6];
      mj_contactForce(m, d.get(), c, f);
      for (int side = 0; side < 2; ++side) {
        const int pad = side == 0 ? pad_l : pad_r;
        if (con.geom1 == pad || con.geom2 == pad) squeeze[side] += f[0];
      }
    }
    std::printf("%s: pads squeeze %.4g N and %.4g N at effort %g N; fingers at %.6g and %.6g m\n",
                name.c_str(), squeeze[0], squeeze[1], g.effort, d->qpos[m->jnt_qposadr[left]],
                d->qpos[m->jnt_qposadr[right]]);
    for (double f : squeeze) EXPECT_NEAR(f, g.effort / 2, kSqueezeRelTol * g.effort / 2);
    // both fingers stopped on the box, symmetric
    EXPECT_NEAR(d->qpos[m->jnt_qposadr[left]], d->qpos[m->jnt_qposadr[right]], kMimicTol);
    const double depth = (2 * half[1] - g.closed_gap - 2 * d->qpos[m->jnt_qposadr[left]]) / 2;
    std::printf("%s: each pad %.3g mm into the box\n", name.c_str(), 1e3 * depth);
    EXPECT_GE(depth, 0);
    EXPECT_LE(depth, kSqueezeDepthTol);
  }
}

}  // namespace
}  // namespace armenv::convert
