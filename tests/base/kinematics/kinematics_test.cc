// DH kinematics: transforms against the paper's Eq. 1-5 and hand-computed poses, forward
// kinematics of the paper arm, and the geometric Jacobian against finite differences of FK.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "base/kinematics/dh.h"

namespace armenv::kinematics {
namespace {

constexpr double kPi = 3.14159265358979323846;
// hand-computed poses and closed forms agree to rounding
constexpr double kPoseTol = 1e-12;
// central differences with step kFdStep have O(h²) truncation error
constexpr double kFdStep = 1e-6;
constexpr double kFdTol = 1e-8;

// the paper arm's DH rows (mjcf/models/paper_arm5.yaml)
DhChain PaperArm() {
  DhChain c;
  c.joints = {{0, kPi / 2, 1.2, 0, false},
              {0.8, 0, 0, 0, false},
              {0.8, 0, 0, 0, false},
              {0, kPi / 2, 0, kPi / 2, false},
              {0, 0, 1.05, 0, false}};
  return c;
}

TEST(KinematicsTest, DhTransformMatchesEq1) {
  // Eq. 1 written out: [cθ, -sθ cα, sθ sα, a cθ; sθ, cθ cα, -cθ sα, a sθ; 0, sα, cα, d]
  const double a = 0.3, alpha = 0.7, d = -0.2, theta = 1.1;
  Eigen::Matrix4d expected;
  expected << std::cos(theta), -std::sin(theta) * std::cos(alpha),
      std::sin(theta) * std::sin(alpha), a * std::cos(theta),  //
      std::sin(theta), std::cos(theta) * std::cos(alpha), -std::cos(theta) * std::sin(alpha),
      a * std::sin(theta),                     //
      0, std::sin(alpha), std::cos(alpha), d,  //
      0, 0, 0, 1;
  EXPECT_LE((DhTransform(a, alpha, d, theta).matrix() - expected).cwiseAbs().maxCoeff(), kPoseTol);
  // and it is the product Rz(θ) Tz(d) Tx(a) Rx(α)
  const Eigen::Isometry3d product =
      Eigen::Isometry3d(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ())) *
      Eigen::Translation3d(0, 0, d) * Eigen::Translation3d(a, 0, 0) *
      Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX());
  EXPECT_LE((DhTransform(a, alpha, d, theta).matrix() - product.matrix()).cwiseAbs().maxCoeff(),
            kPoseTol);
}

TEST(KinematicsTest, PaperArmZeroPoseIsStretchedAlongX) {
  // at q = 0: shoulder at (0, 0, 1.2), links 2-4 and 5 along x0: tool at x = 0.8+0.8+1.05
  const auto frames = LinkFrames(PaperArm(), Eigen::VectorXd::Zero(5));
  ASSERT_EQ(frames.size(), 6u);
  EXPECT_LE((frames[1].translation() - Eigen::Vector3d(0, 0, 1.2)).norm(), kPoseTol);
  EXPECT_LE((frames[2].translation() - Eigen::Vector3d(0.8, 0, 1.2)).norm(), kPoseTol);
  EXPECT_LE((frames[3].translation() - Eigen::Vector3d(1.6, 0, 1.2)).norm(), kPoseTol);
  EXPECT_LE((frames[4].translation() - Eigen::Vector3d(1.6, 0, 1.2)).norm(), kPoseTol);
  EXPECT_LE((frames[5].translation() - Eigen::Vector3d(2.65, 0, 1.2)).norm(), kPoseTol);
  // joint 5's axis z4 continues link 3's direction x3 (the π/2 offset with α4 = π/2)
  EXPECT_LE((frames[4].linear().col(2) - frames[3].linear().col(0)).norm(), kPoseTol);
  // joint 2 and 3 axes are horizontal and parallel; joint 1's is vertical
  EXPECT_LE((frames[0].linear().col(2) - Eigen::Vector3d::UnitZ()).norm(), kPoseTol);
  EXPECT_LE((frames[1].linear().col(2) - frames[2].linear().col(2)).norm(), kPoseTol);
  EXPECT_NEAR(frames[1].linear().col(2).z(), 0, kPoseTol);
}

TEST(KinematicsTest, PaperArmHandComputedPoses) {
  const DhChain arm = PaperArm();
  // waist turned 90°: the stretched arm points along y0
  Eigen::VectorXd q = Eigen::VectorXd::Zero(5);
  q(0) = kPi / 2;
  EXPECT_LE((EndFrame(arm, q).translation() - Eigen::Vector3d(0, 2.65, 1.2)).norm(), kPoseTol);
  // shoulder up 90°: everything straight up from the shoulder
  q.setZero();
  q(1) = kPi / 2;
  EXPECT_LE((EndFrame(arm, q).translation() - Eigen::Vector3d(0, 0, 1.2 + 2.65)).norm(), kPoseTol);
  // elbow (joint 3) down 90°: link 2 along x, then down 0.8 + 1.05
  q.setZero();
  q(2) = -kPi / 2;
  EXPECT_LE((EndFrame(arm, q).translation() - Eigen::Vector3d(0.8, 0, 1.2 - 1.85)).norm(),
            kPoseTol);
  // wrist (joint 4) up 90°: links 2-3 along x, link 4-5 straight up from x = 1.6
  q.setZero();
  q(3) = kPi / 2;
  EXPECT_LE((EndFrame(arm, q).translation() - Eigen::Vector3d(1.6, 0, 1.2 + 1.05)).norm(),
            kPoseTol);
  // the roll joint does not move the tool point, only turns the frame about the axis
  q.setZero();
  q(4) = 1.0;
  const Eigen::Isometry3d rolled = EndFrame(arm, q);
  EXPECT_LE((rolled.translation() - Eigen::Vector3d(2.65, 0, 1.2)).norm(), kPoseTol);
  EXPECT_LE((rolled.linear().col(2) - Eigen::Vector3d::UnitX()).norm(), kPoseTol);
}

TEST(KinematicsTest, PrismaticJointAddsToD) {
  DhChain c;
  c.joints = {{0.1, 0, 0.2, 0.3, true}};
  Eigen::VectorXd q(1);
  q << 0.5;
  const Eigen::Isometry3d h = EndFrame(c, q);
  EXPECT_LE((h.matrix() - DhTransform(0.1, 0, 0.7, 0.3).matrix()).cwiseAbs().maxCoeff(), kPoseTol);
}

TEST(KinematicsTest, WrongSizesThrow) {
  EXPECT_THROW(LinkFrames(PaperArm(), Eigen::VectorXd::Zero(4)), std::invalid_argument);
  EXPECT_THROW(GeometricJacobian(PaperArm(), Eigen::VectorXd::Zero(5), 6, Eigen::Vector3d::Zero()),
               std::invalid_argument);
}

// (chain, q, link, point) => [v; ω] Jacobian by central differences of FK
Eigen::MatrixXd FiniteDifferenceJacobian(const DhChain& chain, const Eigen::VectorXd& q, int link,
                                         const Eigen::Vector3d& point) {
  Eigen::MatrixXd jac(6, chain.size());
  for (int i = 0; i < chain.size(); ++i) {
    Eigen::VectorXd qp = q, qm = q;
    qp(i) += kFdStep;
    qm(i) -= kFdStep;
    const Eigen::Isometry3d fp = LinkFrames(chain, qp)[link];
    const Eigen::Isometry3d fm = LinkFrames(chain, qm)[link];
    jac.block<3, 1>(0, i) = (fp * point - fm * point) / (2 * kFdStep);
    // angular velocity from the skew part of Ṙ Rᵀ
    const Eigen::Matrix3d rdot = (fp.linear() - fm.linear()) / (2 * kFdStep);
    const Eigen::Matrix3d w = rdot * LinkFrames(chain, q)[link].linear().transpose();
    jac.block<3, 1>(3, i) =
        Eigen::Vector3d(w(2, 1) - w(1, 2), w(0, 2) - w(2, 0), w(1, 0) - w(0, 1)) / 2;
  }
  return jac;
}

TEST(KinematicsTest, JacobianMatchesFiniteDifferencesForAnyChain) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-2, 2);
  std::uniform_int_distribution<int> njoints(1, 9);
  for (int trial = 0; trial < 40; ++trial) {
    // random chains of 1-9 joints, some prismatic, plus the paper arm
    DhChain chain = PaperArm();
    if (trial > 0) {
      chain.joints.clear();
      const int n = njoints(rng);
      for (int i = 0; i < n; ++i) {
        chain.joints.push_back({u(rng), u(rng), u(rng), u(rng), u(rng) > 1.2});
      }
    }
    Eigen::VectorXd q(chain.size());
    for (int i = 0; i < q.size(); ++i) q(i) = u(rng);
    for (int link = 0; link <= chain.size(); ++link) {
      const Eigen::Vector3d p(u(rng), u(rng), u(rng));
      const Eigen::MatrixXd jac = GeometricJacobian(chain, q, link, p);
      const Eigen::MatrixXd fd = FiniteDifferenceJacobian(chain, q, link, p);
      EXPECT_LE((jac - fd).cwiseAbs().maxCoeff(), kFdTol)
          << "trial " << trial << " link " << link << "\n"
          << jac << "\nvs\n"
          << fd;
    }
  }
}

}  // namespace
}  // namespace armenv::kinematics
