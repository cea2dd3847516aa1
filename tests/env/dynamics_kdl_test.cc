// Cross-check of the dynamics library against Orocos KDL on serial chains. The KDL chains are
// built here straight from urdfdom (kdl_parser is not in Debian), one segment per URDF joint,
// fixed ones included, so KDL sees the URDF independently of our model builder (which fuses
// fixed links and numbers bodies its own way).
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/jntarray.hpp>
#include <random>
#include <string>
#include <vector>

#include "env/dynamics/dynamics.h"
#include "env/dynamics/urdf_model.h"
#include "tests/env/dynamics_kdl_chain.h"
#include "tests/env/dynamics_test_util.h"

namespace armenv::dynamics {
namespace {

using testing::RandomState;
using testing::RelNear;
using testing::TestUrdfPath;

constexpr int kStates = 20;
constexpr double kKdlAgree = 1e-9;  // relative

struct ChainCase {
  std::string urdf;
  std::string tip;
};

class DynamicsKdl : public ::testing::TestWithParam<ChainCase> {
 protected:
  void SetUp() override {
    const std::string path = TestUrdfPath(GetParam().urdf);
    model_ = ModelFromUrdfFile(path);
    urdf_ = urdf::parseURDFFile(path);
    ASSERT_TRUE(urdf_);
    chain_ = testing::KdlChainTo(*urdf_, GetParam().tip, &names_);
    ASSERT_EQ(static_cast<int>(names_.size()), model_.nv()) << "not a serial chain";
    for (const auto& name : names_) index_.push_back(model_.BodyIndex(name));
  }
  KDL::JntArray ToKdlArray(const Eigen::VectorXd& v) const {
    KDL::JntArray out(model_.nv());
    for (int i = 0; i < model_.nv(); ++i) out(i) = v[index_[i]];
    return out;
  }
  Eigen::VectorXd FromKdl(const KDL::JntArray& a) const {
    Eigen::VectorXd out(model_.nv());
    for (int i = 0; i < model_.nv(); ++i) out[index_[i]] = a(i);
    return out;
  }

  Model model_;
  urdf::ModelInterfaceSharedPtr urdf_;
  KDL::Chain chain_;
  std::vector<std::string> names_;
  std::vector<int> index_;  // KDL joint i => our body index
  std::mt19937 rng_{11};
};

TEST_P(DynamicsKdl, RneaMatchesChainIdSolverRne) {
  const KDL::Vector gravity(model_.gravity.x(), model_.gravity.y(), model_.gravity.z());
  KDL::ChainIdSolver_RNE solver(chain_, gravity);
  Data data(model_);
  for (int n = 0; n < kStates; ++n) {
    const auto s = RandomState(model_, rng_);
    KDL::JntArray tau(model_.nv());
    KDL::Wrenches none(chain_.getNrOfSegments(), KDL::Wrench::Zero());
    ASSERT_EQ(solver.CartToJnt(ToKdlArray(s.q), ToKdlArray(s.qd), ToKdlArray(s.qdd), none, tau), 0);
    Rnea(model_, data, s.q, s.qd, s.qdd);
    EXPECT_TRUE(RelNear(data.tau, FromKdl(tau), kKdlAgree)) << "state " << n;
    InverseDynamicsLagrange(model_, data, s.q, s.qd, s.qdd);
    EXPECT_TRUE(RelNear(data.tau, FromKdl(tau), kKdlAgree)) << "state " << n;
  }
}

TEST_P(DynamicsKdl, MassCoriolisGravityMatchChainDynParam) {
  const KDL::Vector gravity(model_.gravity.x(), model_.gravity.y(), model_.gravity.z());
  KDL::ChainDynParam param(chain_, gravity);
  Data data(model_);
  for (int n = 0; n < kStates; ++n) {
    const auto s = RandomState(model_, rng_);
    const KDL::JntArray q = ToKdlArray(s.q), qd = ToKdlArray(s.qd);
    KDL::JntSpaceInertiaMatrix mass(model_.nv());
    KDL::JntArray coriolis(model_.nv()), grav(model_.nv());
    ASSERT_EQ(param.JntToMass(q, mass), 0);
    ASSERT_EQ(param.JntToCoriolis(q, qd, coriolis), 0);
    ASSERT_EQ(param.JntToGravity(q, grav), 0);
    Eigen::MatrixXd kdl_mass(model_.nv(), model_.nv());
    for (int r = 0; r < model_.nv(); ++r) {
      for (int c = 0; c < model_.nv(); ++c) kdl_mass(index_[r], index_[c]) = mass(r, c);
    }
    ComputeMassMatrix(model_, data, s.q);
    EXPECT_TRUE(RelNear(data.M, kdl_mass, kKdlAgree)) << "state " << n;
    ComputeMassMatrixFromJacobians(model_, data, s.q);
    EXPECT_TRUE(RelNear(data.M, kdl_mass, kKdlAgree)) << "state " << n;
    ComputeCoriolisMatrix(model_, data, s.q, s.qd);
    EXPECT_TRUE(RelNear(Eigen::VectorXd(data.C * s.qd), FromKdl(coriolis), kKdlAgree));
    ComputeGravity(model_, data, s.q);
    EXPECT_TRUE(RelNear(data.g, FromKdl(grav), kKdlAgree)) << "state " << n;
  }
}

INSTANTIATE_TEST_SUITE_P(Chains, DynamicsKdl,
                         ::testing::Values(ChainCase{"arm5", "tool"},
                                           ChainCase{"prismatic", "hand"},
                                           ChainCase{"paper_arm5", "tool"}),
                         [](const auto& info) { return info.param.urdf; });

}  // namespace
}  // namespace armenv::dynamics
