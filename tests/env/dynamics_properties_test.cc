// Properties of the dynamics library that hold for any model: the Lagrange-Euler and
// Newton-Euler methods agree, D is symmetric positive definite, dD/dt - 2C is skew-symmetric,
// the gradient of the potential is g, the energies and the integrators are consistent.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <random>

#include "env/dynamics/dynamics.h"
#include "env/dynamics/urdf_model.h"
#include "tests/env/dynamics_test_util.h"

namespace armenv::dynamics {
namespace {

using testing::RandomState;
using testing::RelNear;
using testing::TestUrdfNames;
using testing::TestUrdfPath;

constexpr int kStates = 20;                 // random states per model
constexpr double kMethodsAgree = 1e-9;      // relative: Lagrange-Euler vs Newton-Euler
constexpr double kFiniteDifference = 1e-7;  // relative: analytic vs central differences
constexpr double kFdStep = 1e-5;            // central-difference step, rad or m
// energy error over 1 s at h = 1 ms, relative to the largest kinetic energy reached; with
// gravity on the arm falls and swings fast, so the bounds are looser
constexpr double kRk4EnergyDrift = 1e-9;
constexpr double kEulerEnergyDrift = 5e-3;  // O(h): 2.4e-3 measured on the paper arm
constexpr double kRk4EnergyDriftGravity = 1e-6;
constexpr double kEulerEnergyDriftGravity = 5e-2;
constexpr double kPowerBalance = 1e-6;  // relative: dE/dt vs qd . (tau - damping qd)

class DynamicsProperties : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override { model_ = ModelFromUrdfFile(TestUrdfPath(GetParam())); }
  Model model_;
  std::mt19937 rng_{20261214};
};

TEST_P(DynamicsProperties, RneaMatchesLagrangeEuler) {
  Data data(model_);
  for (int n = 0; n < kStates; ++n) {
    const auto s = RandomState(model_, rng_);
    Rnea(model_, data, s.q, s.qd, s.qdd);
    const Eigen::VectorXd tau_ne = data.tau;
    InverseDynamicsLagrange(model_, data, s.q, s.qd, s.qdd);
    EXPECT_TRUE(RelNear(data.tau, tau_ne, kMethodsAgree)) << "state " << n;
  }
}

TEST_P(DynamicsProperties, MassMatricesAgreeAndAreSymmetricPositiveDefinite) {
  Data data(model_);
  for (int n = 0; n < kStates; ++n) {
    const auto s = RandomState(model_, rng_);
    ComputeMassMatrix(model_, data, s.q);
    const Eigen::MatrixXd crba = data.M;
    ComputeMassMatrixFromJacobians(model_, data, s.q);
    EXPECT_TRUE(RelNear(crba, data.M, kMethodsAgree)) << "state " << n;
    EXPECT_EQ(crba, crba.transpose());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(crba);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0) << "state " << n;
  }
}

TEST_P(DynamicsProperties, KineticEnergyIsQuadraticFormOfD) {
  Data data(model_);
  for (int n = 0; n < kStates; ++n) {
    const auto s = RandomState(model_, rng_);
    const double k = KineticEnergy(model_, data, s.q, s.qd);
    ComputeMassMatrixFromJacobians(model_, data, s.q);
    EXPECT_NEAR(k, 0.5 * s.qd.dot(data.M * s.qd), kMethodsAgree * std::max(1.0, k));
  }
}

TEST_P(DynamicsProperties, GravityIsGradientOfPotential) {
  Data data(model_);
  for (int n = 0; n < kStates; ++n) {
    const auto s = RandomState(model_, rng_);
    Eigen::VectorXd fd(model_.nv());
    for (int i = 0; i < model_.nv(); ++i) {
      Eigen::VectorXd qp = s.q, qm = s.q;
      qp[i] += kFdStep;
      qm[i] -= kFdStep;
      fd[i] =
          (PotentialEnergy(model_, data, qp) - PotentialEnergy(model_, data, qm)) / (2 * kFdStep);
    }
    ComputeGravity(model_, data, s.q);
    EXPECT_TRUE(RelNear(data.g, fd, kFiniteDifference)) << "state " << n;
    // and Newton-Euler with zero velocity and acceleration gives the same torque
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model_.nv());
    Rnea(model_, data, s.q, zero, zero);
    const Eigen::VectorXd g_ne = data.tau;
    ComputeGravity(model_, data, s.q);
    EXPECT_TRUE(RelNear(data.g, g_ne, kMethodsAgree));
  }
}

TEST_P(DynamicsProperties, MassMatrixDerivativesMatchFiniteDifferences) {
  Data data(model_);
  for (int n = 0; n < kStates / 4; ++n) {
    const auto s = RandomState(model_, rng_);
    ComputeCoriolisMatrix(model_, data, s.q, s.qd);
    const std::vector<Eigen::MatrixXd> dm = data.dM;
    const double scale = data.M.norm();  // rounding in the differences scales with D
    for (int i = 0; i < model_.nv(); ++i) {
      Eigen::VectorXd qp = s.q, qm = s.q;
      qp[i] += kFdStep;
      qm[i] -= kFdStep;
      ComputeMassMatrix(model_, data, qp);
      const Eigen::MatrixXd mp = data.M;
      ComputeMassMatrix(model_, data, qm);
      const Eigen::MatrixXd fd = (mp - data.M) / (2 * kFdStep);
      EXPECT_TRUE(RelNear(dm[i], fd, kFiniteDifference, scale)) << "state " << n << " dq " << i;
    }
  }
}

TEST_P(DynamicsProperties, DDotMinusTwoCIsSkewSymmetric) {
  Data data(model_);
  for (int n = 0; n < kStates; ++n) {
    const auto s = RandomState(model_, rng_);
    // dD/dt by central differences along qd
    ComputeMassMatrix(model_, data, s.q + kFdStep * s.qd);
    const Eigen::MatrixXd mp = data.M;
    ComputeMassMatrix(model_, data, s.q - kFdStep * s.qd);
    const Eigen::MatrixXd d_dot = (mp - data.M) / (2 * kFdStep);
    ComputeCoriolisMatrix(model_, data, s.q, s.qd);
    const Eigen::MatrixXd n_mat = d_dot - 2 * data.C;
    EXPECT_TRUE(RelNear(n_mat + n_mat.transpose(), Eigen::MatrixXd::Zero(model_.nv(), model_.nv()),
                        kFiniteDifference, d_dot.norm()))
        << "state " << n;
  }
}

TEST_P(DynamicsProperties, CoriolisTimesRateMatchesNewtonEulerBias) {
  Data data(model_);
  for (int n = 0; n < kStates; ++n) {
    const auto s = RandomState(model_, rng_);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model_.nv());
    Rnea(model_, data, s.q, s.qd, zero);
    const Eigen::VectorXd bias = data.tau;
    Rnea(model_, data, s.q, zero, zero);
    const Eigen::VectorXd c_ne = bias - data.tau;
    ComputeCoriolisMatrix(model_, data, s.q, s.qd);
    EXPECT_TRUE(RelNear(Eigen::VectorXd(data.C * s.qd), c_ne, kMethodsAgree)) << "state " << n;
  }
}

TEST_P(DynamicsProperties, ForwardDynamicsInvertsInverseDynamics) {
  Data data(model_);
  for (int n = 0; n < kStates; ++n) {
    const auto s = RandomState(model_, rng_);
    ASSERT_TRUE(ForwardDynamics(model_, data, s.q, s.qd, s.tau));
    const Eigen::VectorXd qdd = data.qdd;
    // RNEA at that acceleration gives tau minus the damping torque
    Rnea(model_, data, s.q, s.qd, qdd);
    Eigen::VectorXd damping(model_.nv());
    for (int i = 0; i < model_.nv(); ++i) damping[i] = model_.bodies[i].damping * s.qd[i];
    EXPECT_TRUE(RelNear(Eigen::VectorXd(data.tau + damping), s.tau, kMethodsAgree));
  }
}

TEST_P(DynamicsProperties, ExternalWrenchIsBalancedByJacobianTranspose) {
  Data data(model_);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int n = 0; n < kStates / 4; ++n) {
    const auto s = RandomState(model_, rng_);
    Rnea(model_, data, s.q, s.qd, s.qdd);
    const Eigen::VectorXd free = data.tau;
    Eigen::MatrixXd wrenches = Eigen::MatrixXd::Zero(6, model_.nv());
    const int body = n % model_.nv();
    for (int r = 0; r < 6; ++r) wrenches(r, body) = u(rng_);
    Rnea(model_, data, s.q, s.qd, s.qdd, &wrenches);
    // Jacobian of the body's centre of mass: [linear; angular] per joint
    Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(6, model_.nv());
    for (int k = body; k >= 0; k = model_.bodies[k].parent) {
      jac.col(k).head<3>() = data.axis[k].tail<3>() + data.axis[k].head<3>().cross(data.com[body]);
      jac.col(k).tail<3>() = data.axis[k].head<3>();
    }
    const Eigen::VectorXd expected = free - jac.transpose() * wrenches.col(body);
    EXPECT_TRUE(RelNear(data.tau, expected, kMethodsAgree));
  }
}

// (model, q, qd) => kinetic + potential energy
double Energy(const Model& model, Data& data, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  return KineticEnergy(model, data, q, qd) + PotentialEnergy(model, data, q);
}

TEST_P(DynamicsProperties, IntegratorsConserveEnergyWithoutDamping) {
  Model model = model_;
  for (Body& b : model.bodies) b.damping = 0;
  for (const bool gravity : {false, true}) {
    if (!gravity)
      model.gravity.setZero();
    else
      model.gravity = model_.gravity;
    Data data(model);
    const auto s = RandomState(model, rng_);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nv());
    const double e0 = Energy(model, data, s.q, s.qd);
    // errors relative to the largest kinetic energy reached (gravity converts potential to it)
    double scale = KineticEnergy(model, data, s.q, s.qd);
    Eigen::VectorXd q = s.q, qd = s.qd, q_e = s.q, qd_e = s.qd;
    double worst_rk4 = 0, worst_euler = 0;
    for (int step = 0; step < 1000; ++step) {
      ASSERT_TRUE(StepRk4(model, data, q, qd, zero, 1e-3));
      ASSERT_TRUE(StepSemiImplicitEuler(model, data, q_e, qd_e, zero, 1e-3));
      scale = std::max(scale, KineticEnergy(model, data, q, qd));
      worst_rk4 = std::max(worst_rk4, std::abs(Energy(model, data, q, qd) - e0));
      worst_euler = std::max(worst_euler, std::abs(Energy(model, data, q_e, qd_e) - e0));
    }
    worst_rk4 /= scale;
    worst_euler /= scale;
    EXPECT_LT(worst_rk4, gravity ? kRk4EnergyDriftGravity : kRk4EnergyDrift) << gravity;
    EXPECT_LT(worst_euler, gravity ? kEulerEnergyDriftGravity : kEulerEnergyDrift) << gravity;
    std::printf("%s gravity=%d: energy drift over 1 s: rk4 %.3g, semi-implicit euler %.3g\n",
                GetParam().c_str(), gravity, worst_rk4, worst_euler);
  }
}

TEST_P(DynamicsProperties, PowerBalanceWithDampingAndTorque) {
  Data data(model_);
  for (int n = 0; n < kStates / 4; ++n) {
    const auto s = RandomState(model_, rng_);
    ASSERT_TRUE(ForwardDynamics(model_, data, s.q, s.qd, s.tau));
    const Eigen::VectorXd qdd = data.qdd;
    // dE/dt along the motion by central differences, vs the power of torque and damping
    const double h = 1e-6;
    const double de = (Energy(model_, data, s.q + h * s.qd, s.qd + h * qdd) -
                       Energy(model_, data, s.q - h * s.qd, s.qd - h * qdd)) /
                      (2 * h);
    double power = 0;
    for (int i = 0; i < model_.nv(); ++i) {
      power += s.qd[i] * (s.tau[i] - model_.bodies[i].damping * s.qd[i]);
    }
    EXPECT_NEAR(de, power, kPowerBalance * std::max(1.0, std::abs(power)));
  }
}

INSTANTIATE_TEST_SUITE_P(Urdfs, DynamicsProperties, ::testing::ValuesIn(TestUrdfNames()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace armenv::dynamics
