// Cross-check of the dynamics library against MuJoCo on the same URDFs, each loaded two ways:
// the MJCF our converter (mjcf/convert) writes from the URDF, as the product runs it, and
// MuJoCo's own URDF import (mj_loadXML), which reads the URDF independently of our urdfdom
// reader and converter. MuJoCo-only effects are off: no armature (neither path adds any), all
// constraints disabled (contacts, limits, friction loss).
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Eigenvalues>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "base/mujoco/mujoco_handles.h"
#include "env/dynamics/dynamics.h"
#include "env/dynamics/urdf_model.h"
#include "mjcf/convert/convert.h"
#include "mjcf/convert/urdf_reader.h"
#include "tests/env/dynamics_test_util.h"

namespace armenv::dynamics {
namespace {

using testing::RandomState;
using testing::RelNear;
using testing::TestUrdfNames;
using testing::TestUrdfPath;

constexpr int kStates = 20;
constexpr double kMujocoAgree = 1e-8;  // relative, as the issue asks
// max |q_ours - q_mujoco| over 1 s under the same torques, rad or m. On the converter's MJCF
// (principal inertias written by us): measured below 2e-13 on every model. On MuJoCo's own
// import: 1e-13 on tree and prismatic, up to 1e-6 on arm5, whose full-tensor inertias MuJoCo
// diagonalises (mju_eig3) to only ~1e-7 relative accuracy, so the two models differ by that
// much before any step is taken.
constexpr double kTrajectoryConverted = 1e-10;
constexpr double kTrajectoryImport = 1e-5;

// which MJCF MuJoCo runs for a test URDF
enum class MujocoSource { kConverter, kMujocoImport };

struct MujocoCase {
  std::string urdf;  // a name of TestUrdfNames()
  MujocoSource source;
};

std::vector<MujocoCase> MujocoCases() {
  std::vector<MujocoCase> out;
  for (const auto& name : TestUrdfNames()) {
    out.push_back({name, MujocoSource::kConverter});
    out.push_back({name, MujocoSource::kMujocoImport});
  }
  return out;
}

std::string CaseName(const MujocoCase& c) {
  return c.urdf + (c.source == MujocoSource::kConverter ? "_converted" : "_mujoco_import");
}

// (test URDF, source) => MuJoCo's model of it. The converter fuses fixed joints, as MuJoCo's
// import does, so that each moving body is one rigid body on both sides (xfrc_applied acts at
// the fused body's centre of mass), and adds no actuators or sensors.
ModelPtr LoadMujocoModel(const MujocoCase& c) {
  const std::string path = TestUrdfPath(c.urdf);
  if (c.source == MujocoSource::kMujocoImport) return LoadModelFile(path);
  convert::ConvertOptions options;
  options.fuse_fixed = true;
  options.actuators = convert::ActuatorPolicy::kNone;
  options.sensors = false;
  options.use_ros_package_path = false;
  return LoadModelString(convert::ConvertUrdfFile(path, options).mjcf, c.urdf + ".xml");
}

// our model and MuJoCo's, with the map from our joint order to MuJoCo's dofs
class DynamicsMujoco : public ::testing::TestWithParam<MujocoCase> {
 protected:
  void SetUp() override {
    InitMujoco();
    model_ = ModelFromUrdfFile(TestUrdfPath(GetParam().urdf));
    m_ = LoadMujocoModel(GetParam());
    m_->opt.disableflags |= mjDSBL_CONSTRAINT | mjDSBL_CONTACT | mjDSBL_LIMIT;
    d_ = MakeData(m_.get());
    ASSERT_EQ(m_->nv, model_.nv());
    ASSERT_EQ(m_->nq, model_.nv());
    for (int i = 0; i < model_.nv(); ++i) {
      const int j = mj_name2id(m_.get(), mjOBJ_JOINT, model_.bodies[i].joint_name.c_str());
      ASSERT_GE(j, 0) << model_.bodies[i].joint_name;
      ASSERT_EQ(m_->dof_armature[m_->jnt_dofadr[j]], 0);
      dof_.push_back(m_->jnt_dofadr[j]);
      body_.push_back(m_->jnt_bodyid[j]);
    }
  }
  // (ours) => MuJoCo's qpos/qvel/qacc layout, and back
  void ToMujoco(const Eigen::VectorXd& v, mjtNum* out) const {
    for (int i = 0; i < model_.nv(); ++i) out[dof_[i]] = v[i];
  }
  Eigen::VectorXd FromMujoco(const mjtNum* in) const {
    Eigen::VectorXd v(model_.nv());
    for (int i = 0; i < model_.nv(); ++i) v[i] = in[dof_[i]];
    return v;
  }
  Eigen::MatrixXd FullMassMatrix() const {
    std::vector<mjtNum> full(m_->nv * m_->nv);
    mj_fullM(m_.get(), full.data(), d_->qM);
    Eigen::MatrixXd out(model_.nv(), model_.nv());
    for (int r = 0; r < model_.nv(); ++r) {
      for (int c = 0; c < model_.nv(); ++c) out(r, c) = full[dof_[r] * m_->nv + dof_[c]];
    }
    return out;
  }

  double TrajectoryTolerance() const {
    return GetParam().source == MujocoSource::kConverter ? kTrajectoryConverted : kTrajectoryImport;
  }

  Model model_;
  ModelPtr m_;
  DataPtr d_;
  std::vector<int> dof_, body_;
  std::mt19937 rng_{4};
};

TEST_P(DynamicsMujoco, MassMatrixMatchesFullM) {
  Data data(model_);
  for (int n = 0; n < kStates; ++n) {
    const auto s = RandomState(model_, rng_);
    ToMujoco(s.q, d_->qpos);
    mj_forward(m_.get(), d_.get());
    ComputeMassMatrix(model_, data, s.q);
    EXPECT_TRUE(RelNear(data.M, FullMassMatrix(), kMujocoAgree)) << "state " << n;
    ComputeMassMatrixFromJacobians(model_, data, s.q);
    EXPECT_TRUE(RelNear(data.M, FullMassMatrix(), kMujocoAgree)) << "state " << n;
  }
}

TEST_P(DynamicsMujoco, GravityAndCoriolisMatchBias) {
  Data data(model_);
  for (int n = 0; n < kStates; ++n) {
    const auto s = RandomState(model_, rng_);
    // gravity: qfrc_bias at zero velocity
    ToMujoco(s.q, d_->qpos);
    mju_zero(d_->qvel, m_->nv);
    mj_forward(m_.get(), d_.get());
    const Eigen::VectorXd g_mj = FromMujoco(d_->qfrc_bias);
    ComputeGravity(model_, data, s.q);
    EXPECT_TRUE(RelNear(data.g, g_mj, kMujocoAgree)) << "state " << n;
    // C qd: qfrc_bias minus gravity
    ToMujoco(s.qd, d_->qvel);
    mj_forward(m_.get(), d_.get());
    const Eigen::VectorXd c_mj = FromMujoco(d_->qfrc_bias) - g_mj;
    ComputeCoriolisMatrix(model_, data, s.q, s.qd);
    EXPECT_TRUE(RelNear(Eigen::VectorXd(data.C * s.qd), c_mj, kMujocoAgree)) << "state " << n;
    // mj_rne without acceleration is the same bias
    std::vector<mjtNum> rne(m_->nv);
    mj_rne(m_.get(), d_.get(), 0, rne.data());
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model_.nv());
    Rnea(model_, data, s.q, s.qd, zero);
    EXPECT_TRUE(RelNear(data.tau, FromMujoco(rne.data()), kMujocoAgree)) << "state " << n;
  }
}

TEST_P(DynamicsMujoco, InverseDynamicsMatchesMjInverse) {
  Data data(model_);
  for (int n = 0; n < kStates; ++n) {
    const auto s = RandomState(model_, rng_);
    ToMujoco(s.q, d_->qpos);
    ToMujoco(s.qd, d_->qvel);
    ToMujoco(s.qdd, d_->qacc);
    mj_inverse(m_.get(), d_.get());
    // mj_inverse subtracts passive forces (joint damping); ours is the rigid-body torque
    Eigen::VectorXd damping(model_.nv());
    for (int i = 0; i < model_.nv(); ++i) damping[i] = model_.bodies[i].damping * s.qd[i];
    const Eigen::VectorXd tau_mj = FromMujoco(d_->qfrc_inverse);
    Rnea(model_, data, s.q, s.qd, s.qdd);
    EXPECT_TRUE(RelNear(Eigen::VectorXd(data.tau + damping), tau_mj, kMujocoAgree));
    InverseDynamicsLagrange(model_, data, s.q, s.qd, s.qdd);
    EXPECT_TRUE(RelNear(Eigen::VectorXd(data.tau + damping), tau_mj, kMujocoAgree));
  }
}

TEST_P(DynamicsMujoco, ForwardDynamicsMatchesMjForwardWithExternalWrench) {
  Data data(model_);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int n = 0; n < kStates; ++n) {
    const auto s = RandomState(model_, rng_);
    Eigen::MatrixXd wrenches(6, model_.nv());
    for (int c = 0; c < model_.nv(); ++c) {
      for (int r = 0; r < 6; ++r) wrenches(r, c) = u(rng_);
    }
    // MuJoCo: tau as qfrc_applied, wrenches as xfrc_applied (force, torque at the com)
    ToMujoco(s.q, d_->qpos);
    ToMujoco(s.qd, d_->qvel);
    ToMujoco(s.tau, d_->qfrc_applied);
    mju_zero(d_->xfrc_applied, 6 * m_->nbody);
    for (int i = 0; i < model_.nv(); ++i) {
      for (int r = 0; r < 6; ++r) d_->xfrc_applied[6 * body_[i] + r] = wrenches(r, i);
    }
    mj_forward(m_.get(), d_.get());
    const Eigen::VectorXd qacc_mj = FromMujoco(d_->qacc);
    // ours: the torque that holds the wrenches with zero acceleration, added to tau
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model_.nv());
    Rnea(model_, data, s.q, zero, zero, &wrenches);
    const Eigen::VectorXd with = data.tau;
    Rnea(model_, data, s.q, zero, zero);
    const Eigen::VectorXd generalized = data.tau - with;  // J^T wrench
    ASSERT_TRUE(ForwardDynamics(model_, data, s.q, s.qd, s.tau + generalized));
    // solving with D amplifies D's relative differences by up to its condition number
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(data.M, Eigen::EigenvaluesOnly);
    const double condition = eig.eigenvalues().maxCoeff() / eig.eigenvalues().minCoeff();
    EXPECT_TRUE(RelNear(data.qdd, qacc_mj, kMujocoAgree * condition)) << "state " << n;
  }
  mju_zero(d_->xfrc_applied, 6 * m_->nbody);
}

// (random state) => the same state with moderate torques: gravity compensation at the start plus
// up to 0.5 rad/s^2 (m/s^2) of acceleration per joint, so that 1 s stays a smooth motion
testing::State ModerateTorques(const Model& model, testing::State s, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  Data data(model);
  ComputeMassMatrix(model, data, s.q);
  const Eigen::MatrixXd m = data.M;
  ComputeGravity(model, data, s.q);
  for (int i = 0; i < model.nv(); ++i) s.tau[i] = data.g[i] + u(rng) * m(i, i);
  s.qd *= 0.25;
  return s;
}

// (integrator) => worst joint difference between ours and MuJoCo's over 1 s of constant torques
double TrajectoryGap(const Model& model, const mjModel* m, mjData* d, const std::vector<int>& dof,
                     bool rk4, const testing::State& s) {
  Data data(model);
  Eigen::VectorXd q = s.q, qd = s.qd;
  mj_resetData(m, d);
  for (int i = 0; i < model.nv(); ++i) {
    d->qpos[dof[i]] = s.q[i];
    d->qvel[dof[i]] = s.qd[i];
    d->qfrc_applied[dof[i]] = s.tau[i];
  }
  const int steps = static_cast<int>(std::lround(1.0 / m->opt.timestep));
  double worst = 0;
  for (int n = 0; n < steps; ++n) {
    mj_step(m, d);
    const bool ok = rk4 ? StepRk4(model, data, q, qd, s.tau, m->opt.timestep)
                        : StepSemiImplicitEuler(model, data, q, qd, s.tau, m->opt.timestep);
    if (!ok) return INFINITY;
    for (int i = 0; i < model.nv(); ++i) worst = std::max(worst, std::abs(q[i] - d->qpos[dof[i]]));
  }
  return worst;
}

TEST_P(DynamicsMujoco, Rk4TrajectoryFollowsMujocoForOneSecond) {
  m_->opt.integrator = mjINT_RK4;
  m_->opt.timestep = 1e-3;
  for (int n = 0; n < 2; ++n) {
    const auto s = ModerateTorques(model_, RandomState(model_, rng_), rng_);
    const double gap = TrajectoryGap(model_, m_.get(), d_.get(), dof_, true, s);
    std::printf("%s rk4: max joint gap to MuJoCo over 1 s: %.3g\n", CaseName(GetParam()).c_str(),
                gap);
    EXPECT_LT(gap, TrajectoryTolerance());
  }
}

TEST_P(DynamicsMujoco, EulerTrajectoryFollowsMujocoForOneSecond) {
  // MuJoCo's Euler treats damping implicitly; compare with damping off on both sides
  Model model = model_;
  for (Body& b : model.bodies) b.damping = 0;
  mju_zero(m_->dof_damping, m_->nv);
  m_->opt.integrator = mjINT_EULER;
  m_->opt.timestep = 1e-3;
  for (int n = 0; n < 2; ++n) {
    const auto s = ModerateTorques(model, RandomState(model, rng_), rng_);
    const double gap = TrajectoryGap(model, m_.get(), d_.get(), dof_, false, s);
    std::printf("%s euler: max joint gap to MuJoCo over 1 s: %.3g\n", CaseName(GetParam()).c_str(),
                gap);
    EXPECT_LT(gap, TrajectoryTolerance());
  }
}

INSTANTIATE_TEST_SUITE_P(Urdfs, DynamicsMujoco, ::testing::ValuesIn(MujocoCases()),
                         [](const auto& info) { return CaseName(info.param); });

// urdfdom logs through console_bridge's one process-wide handler: the converter and the dynamics
// model read URDFs through base/urdf's one capture, so on two threads each gets its own errors
// (with a capture and a mutex each, as before, the two swapped the handler under each other:
// this test then crashed within 3000 rounds, a handler used after its scope ended)
TEST(DynamicsUrdf, ConverterAndDynamicsCaptureTheirOwnUrdfdomErrorsOnTwoThreads) {
  constexpr int kRounds = 3000;
  auto urdf = [](const std::string& parent) {
    return "<robot name=\"r\"><link name=\"base\"/><link name=\"arm\"/>"
           "<joint name=\"j\" type=\"fixed\"><parent link=\"" +
           parent + "\"/><child link=\"arm\"/></joint></robot>";
  };
  const std::string for_convert = urdf("missing_parent_a");
  const std::string for_dynamics = urdf("missing_parent_b");
  int convert_own = 0, dynamics_own = 0;
  std::thread converter([&] {
    for (int k = 0; k < kRounds; ++k) {
      try {
        (void)convert::ReadUrdfString(for_convert, "a.urdf", ".");
      } catch (const std::exception& e) {
        const std::string what = e.what();
        convert_own += what.find("missing_parent_a") != std::string::npos &&
                       what.find("missing_parent_b") == std::string::npos;
      }
    }
  });
  for (int k = 0; k < kRounds; ++k) {
    try {
      (void)ModelFromUrdfString(for_dynamics, "b.urdf");
    } catch (const std::exception& e) {
      const std::string what = e.what();
      dynamics_own += what.find("missing_parent_b") != std::string::npos &&
                      what.find("missing_parent_a") == std::string::npos;
    }
  }
  converter.join();
  EXPECT_EQ(convert_own, kRounds);
  EXPECT_EQ(dynamics_own, kRounds);
}

}  // namespace
}  // namespace armenv::dynamics
