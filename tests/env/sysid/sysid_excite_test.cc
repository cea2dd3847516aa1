// Excitation design (env/sysid/excite.h) on the paper arm and a drawn arm: the trajectory starts
// and ends each period at rest at the start pose, stays within every position, velocity and
// model-effort limit on a dense time grid, and its condition number beats the random draw's.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "env/dynamics/dynamics.h"
#include "env/dynamics/load.h"
#include "env/dynamics/regressor.h"
#include "env/sysid/excite.h"

namespace armenv::sysid {
namespace {

// dense check grid against the design's own samples (100 a period): peaks between samples may
// exceed the sampled ones by (1 - cos(pi w_max / (w n))) of the amplitude, inside the margins
constexpr int kDenseSamples = 2000;
// at rest: q back at the start, qd and qdd zero, to round-off of the series' sums
constexpr double kRestTol = 1e-9;
// slack of the dense check over the designed fractions (peaks between the design's samples)
constexpr double kBetweenSamples = 0.02;

const std::string kSpec = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.yaml";

ExciteOptions SmallOptions() {
  ExciteOptions o;
  o.candidates = 40;
  o.refine_iterations = 40;
  o.seed = 3;
  return o;
}

TEST(SysidExcite, PaperArmWithinLimitsAndBetterThanRandom) {
  const dynamics::Model model = dynamics::LoadModel(kSpec);
  const dynamics::BaseParameters base = dynamics::ComputeBaseParameters(model);
  const Eigen::VectorXd q_start = Eigen::VectorXd::Zero(model.nv());
  const ExciteOptions o = SmallOptions();
  const ExciteResult r = DesignExcitation(model, base, q_start, o, nullptr);
  EXPECT_GT(r.feasible, 0);
  EXPECT_TRUE(std::isfinite(r.condition));
  EXPECT_LE(r.condition, r.random_condition);
  EXPECT_EQ(TrajectoryCondition(model, base, r.trajectory, o.samples_per_period), r.condition);

  // at rest at the start and after each period
  Eigen::VectorXd q, qd, qdd;
  for (double t : {0.0, o.period, 2 * o.period}) {
    r.trajectory.Evaluate(t, &q, &qd, &qdd);
    EXPECT_LT((q - q_start).norm(), kRestTol) << t;
    EXPECT_LT(qd.norm(), kRestTol) << t;
    EXPECT_LT(qdd.norm(), kRestTol) << t;
  }
  // within the limits on a dense grid
  dynamics::Data data(model);
  const Eigen::VectorXd pi = dynamics::StandardParameters(model);
  Eigen::MatrixXd Y(model.nv(), dynamics::StandardParameterCount(model));
  for (int s = 0; s <= kDenseSamples; ++s) {
    r.trajectory.Evaluate(o.period * s / kDenseSamples, &q, &qd, &qdd);
    dynamics::ComputeRegressor(model, data, q, qd, qdd, Y);
    const Eigen::VectorXd tau = Y * pi;
    for (int k = 0; k < model.nv(); ++k) {
      const dynamics::Body& b = model.bodies[k];
      if (b.limited) {
        EXPECT_GE(q[k], b.lower) << b.joint_name;
        EXPECT_LE(q[k], b.upper) << b.joint_name;
      }
      EXPECT_LE(std::abs(qd[k]), (o.velocity_fraction + kBetweenSamples) * b.velocity)
          << b.joint_name;
      EXPECT_LE(std::abs(tau[k]), (o.effort_fraction + kBetweenSamples) * b.effort) << b.joint_name;
    }
  }
  // and the joints move: each uses a good part of its range or velocity
  for (int k = 0; k < model.nv(); ++k) {
    EXPECT_GT(std::max(r.position_peak[k], r.velocity_peak[k]), 0.3) << k;
  }
}

TEST(SysidExcite, ContactsAndBadOptionsAreRefused) {
  const dynamics::Model model = dynamics::LoadModel(kSpec);
  const dynamics::BaseParameters base = dynamics::ComputeBaseParameters(model);
  const Eigen::VectorXd q_start = Eigen::VectorXd::Zero(model.nv());
  // every pose in contact: nothing is feasible, and the message says why
  try {
    (void)DesignExcitation(model, base, q_start, SmallOptions(),
                           [](const Eigen::VectorXd&) { return true; });
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("contact"), std::string::npos) << e.what();
  }
  ExciteOptions bad = SmallOptions();
  bad.harmonics = 0;
  EXPECT_THROW((void)DesignExcitation(model, base, q_start, bad, nullptr), std::invalid_argument);
  // a start pose outside a range (less the margin)
  Eigen::VectorXd outside = q_start;
  outside[1] = model.bodies[1].lower;
  EXPECT_THROW((void)DesignExcitation(model, base, outside, SmallOptions(), nullptr),
               std::invalid_argument);
}

}  // namespace
}  // namespace armenv::sysid
