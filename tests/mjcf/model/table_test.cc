// `model table`'s data: the paper's Table 5 reproduced from the spec's shapes, the table's own
// inconsistencies found, and the effort limits checked against the worst static gravity torque.
#include "mjcf/model/table.h"

#include <gtest/gtest.h>

#include <random>

#include "base/kinematics/dh.h"

namespace armenv::model {
namespace {

// the effort limits must exceed the worst static gravity torque by this factor
constexpr double kEffortMargin = 1.5;
// finite-difference step and tolerance for the potential-energy gradient (N·m)
constexpr double kFdStep = 1e-6;
constexpr double kFdTol = 1e-5;

const std::string kPaperSpec = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.yaml";

const ReferenceCheck& Find(const std::vector<ReferenceCheck>& checks, const std::string& link) {
  for (const auto& c : checks)
    if (c.link == link) return c;
  throw std::runtime_error("no check for " + link);
}

std::string AllFindings(const ReferenceCheck& c) {
  std::string s;
  for (const auto& f : c.findings) s += f + "\n";
  return s;
}

TEST(TableTest, ReproducesTable5ForLinks0And2To5) {
  const RobotSpec spec = LoadSpecFile(kPaperSpec);
  const auto checks = CheckReferences(spec);
  ASSERT_EQ(checks.size(), 6u);
  // inertias to the printed three decimals (half a unit of the last place)
  for (const char* link : {"base_link", "link_02", "link_03", "link_04", "link_05"}) {
    const ReferenceCheck& c = Find(checks, link);
    EXPECT_TRUE(c.inertia_matches)
        << link << ": " << c.moments.transpose() << " vs " << c.printed.transpose();
    EXPECT_LE((c.moments - c.printed).cwiseAbs().maxCoeff(), 5e-4) << link;
  }
  // masses of links 0 and 2-4 too
  for (const char* link : {"base_link", "link_02", "link_03", "link_04"}) {
    EXPECT_TRUE(Find(checks, link).mass_matches) << link;
    EXPECT_TRUE(Find(checks, link).findings.empty()) << AllFindings(Find(checks, link));
  }
  // the convention: cube about its centre, cylinders about the link frame at their end
  const auto rows = LinkInertiaTable(spec);
  EXPECT_NEAR(rows[0].props.inertia(0, 0), 170.667, 5e-4);
  EXPECT_NEAR(rows[4].inertia_origin(0, 0), 12.679, 5e-4);
  EXPECT_NEAR(rows[4].inertia_origin(2, 2), 0.651, 5e-4);
  EXPECT_NEAR(rows[5].inertia_origin(2, 2), 0.204, 5e-4);
}

TEST(TableTest, ReportsLink5MassMisprint) {
  const auto checks = CheckReferences(LoadSpecFile(kPaperSpec));
  const ReferenceCheck& c = Find(checks, "link_05");
  EXPECT_FALSE(c.mass_matches);
  EXPECT_TRUE(c.inertia_matches);
  EXPECT_NEAR(c.mass, 18.096, 5e-4);
  const std::string f = AllFindings(c);
  EXPECT_NE(f.find("fits mass 18.096"), std::string::npos) << f;
  EXPECT_NE(f.find("not the printed mass 18.056"), std::string::npos) << f;
}

TEST(TableTest, ReportsLink1MatchesNoCylinder) {
  const auto checks = CheckReferences(LoadSpecFile(kPaperSpec));
  const ReferenceCheck& c = Find(checks, "link_01");
  EXPECT_FALSE(c.inertia_matches);
  const std::string f = AllFindings(c);
  EXPECT_NE(f.find("no uniform cylinder of density 1024 and mass 9.655"), std::string::npos) << f;
  // the independent reading: Izz = ½ m r² = 9.655 needs r = √2, the volume then gives h
  const CylinderFit fit =
      FitUniformCylinder(9.655, 1024, Eigen::Vector3d(13.235, 13.235, 9.655), 3);
  EXPECT_FALSE(fit.possible);
  EXPECT_NEAR(fit.radius, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(fit.height, 9.655 / 1024 / (3.14159265358979323846 * 2), 1e-12);
}

TEST(TableTest, CylinderFitAcceptsARealCylinderRow) {
  // Table 5's links 2-4 row is a real cylinder of density 1024 about its end
  const CylinderFit fit =
      FitUniformCylinder(57.906, 1024, Eigen::Vector3d(12.679, 12.679, 0.651), 3);
  EXPECT_TRUE(fit.possible);
  EXPECT_NEAR(fit.radius, 0.15, 1e-3);
  EXPECT_NEAR(fit.height, 0.8, 1e-3);
}

TEST(TableTest, GravityTorquesAreTheGradientOfPotentialEnergy) {
  const RobotSpec spec = LoadSpecFile(kPaperSpec);
  const kinematics::DhChain chain = ChainFromSpec(spec);
  // V(q) = −Σ m_j g·c_j(q), τ_gravity = ∂V/∂q
  auto potential = [&](const Eigen::VectorXd& q) {
    const auto frames = kinematics::LinkFrames(chain, q);
    double v = 0;
    for (size_t j = 0; j < spec.links.size(); ++j) {
      const MassProperties mp = LinkMassProperties(spec.links[j]);
      v -= mp.mass * spec.gravity.dot(frames[j] * mp.com);
    }
    return v;
  };
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::VectorXd q(5);
    for (int i = 0; i < 5; ++i) q(i) = u(rng);
    const Eigen::VectorXd tau = GravityTorques(spec, q);
    for (int i = 0; i < 5; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp(i) += kFdStep;
      qm(i) -= kFdStep;
      EXPECT_NEAR(tau(i), (potential(qp) - potential(qm)) / (2 * kFdStep), kFdTol) << i;
    }
  }
}

TEST(TableTest, EffortLimitsHoldTheArmAgainstGravity) {
  const RobotSpec spec = LoadSpecFile(kPaperSpec);
  const auto loads = WorstGravityLoads(spec, 2000);
  ASSERT_EQ(loads.size(), 5u);
  for (const auto& l : loads) {
    EXPECT_GE(l.effort_limit, kEffortMargin * l.worst) << l.joint;
  }
  // the stretched-out pose is the worst case for the shoulder: g·Σ m·arm = 2493 N·m
  EXPECT_NEAR(loads[1].worst, 2493.2, 0.1);
  EXPECT_NEAR(loads[2].worst, 1215.1, 0.1);
  EXPECT_NEAR(loads[3].worst, 391.4, 0.1);
}

TEST(TableTest, GripperFingersLoadTheArm) {
  // the shipped gripper arms hold themselves with their fingers counted
  for (const char* name : {"paper_arm5_gripper", "desk_arm6_gripper"}) {
    SCOPED_TRACE(name);
    RobotSpec spec =
        LoadSpecFile(std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/" + name + ".yaml");
    for (const auto& l : WorstGravityLoads(spec, 2000)) {
      EXPECT_GE(l.effort_limit, kEffortMargin * l.worst) << l.joint;
    }
    // at q = 0 the fingers add their weight times their lever about the shoulder (joint 2,
    // horizontal): the arm is stretched out along x0, the fingers' com beyond the tool point
    const Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<int>(spec.joints.size()));
    const Eigen::VectorXd with = GravityTorques(spec, q);
    double mass = 0;
    Eigen::Vector3d moment = Eigen::Vector3d::Zero();
    const Eigen::Isometry3d tool_link =
        kinematics::LinkFrames(ChainFromSpec(spec), q)[spec.tool->link_index];
    for (bool left : {true, false}) {
      const MassProperties f = LinkMassProperties(GripperFingerLink(spec, left));
      mass += f.mass;
      moment += f.mass * (tool_link * (spec.tool->xyz + f.com));
    }
    spec.gripper.reset();
    const Eigen::VectorXd without = GravityTorques(spec, q);
    const double lever = moment.x() / mass;  // the shoulder axis passes through x = 0
    EXPECT_NEAR(std::abs(with(1) - without(1)), mass * 9.81 * lever, 1e-9 * std::abs(with(1)));
    EXPECT_GT(std::abs(with(1)), std::abs(without(1)));
  }
}

}  // namespace
}  // namespace armenv::model
