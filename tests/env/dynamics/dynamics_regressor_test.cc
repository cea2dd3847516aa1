// The inverse-dynamics regressor (env/dynamics/regressor.h): Y pi equals the recursive
// Newton-Euler torque (plus the joint terms) on random states, for the test URDFs, the paper arm
// and arms drawn from its spec; the base parameters reproduce the torque and are exactly as many
// as the stacked regressor's rank.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cstdio>
#include <random>
#include <string>

#include "env/dynamics/dynamics.h"
#include "env/dynamics/regressor.h"
#include "env/dynamics/urdf_model.h"
#include "mjcf/model/spec.h"
#include "mjcf/model/spec_draw.h"
#include "mjcf/model/urdf_writer.h"
#include "tests/env/dynamics/dynamics_test_util.h"

namespace armenv::dynamics {
namespace {

// Y pi against RNEA, relative to the torque's size (the issue's figure)
constexpr double kRegressorTol = 1e-9;
constexpr int kStates = 50;

const std::string kSpec = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.yaml";
const char* kDraws = R"(dh_a: {scale: {uniform: [0.8, 1.2]}}
dh_d: {offset: {normal: [0, 0.05], clip: [-0.1, 0.1]}}
shape_size: {scale: {uniform: [0.8, 1.2]}}
density: {scale: {log_uniform: [0.5, 2]}}
)";

// the models under test: the hand-written URDFs, the paper arm, three drawn arms
std::vector<std::pair<std::string, Model>> Models() {
  std::vector<std::pair<std::string, Model>> out;
  for (const auto& name : testing::TestUrdfNames()) {
    out.emplace_back(name, ModelFromUrdfFile(testing::TestUrdfPath(name)));
  }
  const model::RobotSpec spec = model::LoadSpecFile(kSpec);
  const model::SpecDraws draws = model::ParseSpecDraws(kDraws, "draws.yaml");
  for (uint64_t seed : {1u, 2u, 3u}) {
    out.emplace_back("drawn " + std::to_string(seed),
                     ModelFromUrdfString(model::SpecToUrdf(model::DrawSpec(spec, draws, seed))));
  }
  return out;
}

// (rng, n) => joint terms: damping, Coulomb, armature per joint, all > 0
Eigen::VectorXd RandomJointTerms(std::mt19937& rng, int nv) {
  std::uniform_real_distribution<double> u(0.1, 3);
  Eigen::VectorXd a(nv);
  for (int i = 0; i < nv; ++i) a[i] = u(rng);
  return a;
}

TEST(DynamicsRegressor, EqualsRneaOnRandomStates) {
  std::mt19937 rng(5);
  for (const auto& [name, model] : Models()) {
    const int nv = model.nv();
    Data data(model);
    const Eigen::VectorXd pi = StandardParameters(model);
    Eigen::MatrixXd Y(nv, StandardParameterCount(model));
    for (int s = 0; s < kStates; ++s) {
      const testing::State st = testing::RandomState(model, rng);
      ComputeRegressor(model, data, st.q, st.qd, st.qdd, Y);
      Rnea(model, data, st.q, st.qd, st.qdd);
      // the model's damping and friction columns add their terms
      Eigen::VectorXd expected = data.tau;
      for (int i = 0; i < nv; ++i) {
        const double sign = st.qd[i] > 0 ? 1 : st.qd[i] < 0 ? -1 : 0;
        expected[i] += model.bodies[i].damping * st.qd[i] + model.bodies[i].friction * sign;
      }
      EXPECT_TRUE(testing::RelNear(Y * pi, expected, kRegressorTol)) << name << " state " << s;
    }
  }
}

TEST(DynamicsRegressor, JointTermsAreDampingCoulombArmature) {
  std::mt19937 rng(6);
  const Model model = ModelFromUrdfFile(testing::TestUrdfPath("paper_arm5"));
  const int nv = model.nv();
  const Eigen::VectorXd armature = RandomJointTerms(rng, nv);
  Eigen::VectorXd pi = StandardParameters(model, armature);
  for (int i = 0; i < nv; ++i) {
    pi[JointColumn(model, i, 0)] = 0.5 + i;
    pi[JointColumn(model, i, 1)] = 2.0 + i;
  }
  // the regressor's joint terms against MuJoCo's: (M + diag(armature)) qdd + bias + d qd + f sign
  Data data(model);
  Eigen::MatrixXd Y(nv, StandardParameterCount(model));
  for (int s = 0; s < kStates; ++s) {
    const testing::State st = testing::RandomState(model, rng);
    ComputeRegressor(model, data, st.q, st.qd, st.qdd, Y);
    Rnea(model, data, st.q, st.qd, st.qdd);
    Eigen::VectorXd expected = data.tau;
    for (int i = 0; i < nv; ++i) {
      expected[i] +=
          armature[i] * st.qdd[i] + (0.5 + i) * st.qd[i] + (2.0 + i) * (st.qd[i] > 0 ? 1 : -1);
    }
    EXPECT_TRUE(testing::RelNear(Y * pi, expected, kRegressorTol)) << "state " << s;
  }
}

TEST(DynamicsRegressor, ParametersRoundTripThroughTheModel) {
  std::mt19937 rng(7);
  for (const auto& [name, model] : Models()) {
    const Eigen::VectorXd armature = RandomJointTerms(rng, model.nv());
    const Eigen::VectorXd pi = StandardParameters(model, armature);
    Eigen::VectorXd back;
    const Model again = ModelWithParameters(model, pi, &back);
    EXPECT_TRUE(testing::RelNear(StandardParameters(again, back), pi, 1e-13)) << name;
  }
  const Model model = ModelFromUrdfFile(testing::TestUrdfPath("arm5"));
  Eigen::VectorXd pi = StandardParameters(model);
  pi[InertialColumn(2, 0)] = 0;
  EXPECT_THROW((void)ModelWithParameters(model, pi), std::invalid_argument);
  Eigen::MatrixXd wrong(model.nv(), 3);
  Data data(model);
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(model.nv());
  EXPECT_THROW(ComputeRegressor(model, data, z, z, z, wrong), std::invalid_argument);
}

TEST(DynamicsRegressor, BaseParametersReproduceTheTorqueAtFullRank) {
  std::mt19937 rng(8);
  for (const auto& [name, model] : Models()) {
    const int nv = model.nv(), np = StandardParameterCount(model);
    const BaseParameters base = ComputeBaseParameters(model);
    ASSERT_GT(base.rank, 0) << name;
    ASSERT_LT(base.rank, np) << name;
    EXPECT_EQ(static_cast<int>(base.independent.size() + base.dependent.size()), np);
    EXPECT_EQ(static_cast<int>(base.names.size()), base.rank);
    // random physical parameters (not only the model's): Y_b beta = Y pi on fresh states
    Eigen::VectorXd pi = StandardParameters(model, RandomJointTerms(rng, nv));
    std::uniform_real_distribution<double> scale(0.5, 1.5);
    for (int c = 0; c < np; ++c) pi[c] *= scale(rng);
    const Eigen::VectorXd beta = base.map * pi;
    Data data(model);
    Eigen::MatrixXd Y(nv, np);
    Eigen::MatrixXd stacked(kStates * nv, base.rank);
    for (int s = 0; s < kStates; ++s) {
      const testing::State st = testing::RandomState(model, rng);
      ComputeRegressor(model, data, st.q, st.qd, st.qdd, Y);
      const Eigen::MatrixXd Yb = BaseRegressor(base, Y);
      EXPECT_TRUE(testing::RelNear(Yb * beta, Y * pi, kRegressorTol)) << name << " state " << s;
      stacked.middleRows(s * nv, nv) = Yb;
    }
    // the base regressor has full column rank on fresh states: rank = number of base parameters
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(stacked);
    qr.setThreshold(kBaseRankTolerance);
    EXPECT_EQ(qr.rank(), base.rank) << name;
  }
}

TEST(DynamicsRegressor, PaperArmBaseParameters) {
  // the paper arm: 5 revolute joints, 65 standard parameters. Joint 1 is vertical: only its
  // link's Izz (with its armature) moves it; joint 2 is horizontal, so link 1's other nine
  // parameters never move a joint.
  const Model model = ModelFromUrdfFile(testing::TestUrdfPath("paper_arm5"));
  const BaseParameters base = ComputeBaseParameters(model);
  const std::vector<std::string> names = StandardParameterNames(model);
  ASSERT_EQ(static_cast<int>(names.size()), 65);
  for (int j = 0; j < 9; ++j) {
    EXPECT_TRUE(base.unidentifiable[InertialColumn(0, j)]) << names[InertialColumn(0, j)];
  }
  EXPECT_FALSE(base.unidentifiable[InertialColumn(0, 9)]);
  // every damping and Coulomb term stands alone; the regressor's rank is 65 minus the groups
  for (int i = 0; i < model.nv(); ++i) {
    for (int k = 0; k < 2; ++k) {
      const int c = JointColumn(model, i, k);
      EXPECT_NE(std::find(base.independent.begin(), base.independent.end(), c),
                base.independent.end())
          << names[c];
    }
  }
  // a second, different sampling finds the same rank
  EXPECT_EQ(ComputeBaseParameters(model, 300, 99).rank, base.rank);
  std::printf("paper arm: %d base parameters of %zu\n", base.rank, names.size());
  for (const auto& n : base.names) std::printf("  %s\n", n.c_str());
}

}  // namespace
}  // namespace armenv::dynamics
