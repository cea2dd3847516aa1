// Shared helpers of the dynamics tests: test models, random states, relative comparisons.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>
#include <string>
#include <vector>

#include "env/dynamics/dynamics.h"

namespace armenv::dynamics::testing {

// the hand-written URDFs of tests/testdata/dynamics: serial arm, branching tree, prismatic joints
inline std::vector<std::string> TestUrdfNames() {
  return {"arm5", "tree", "prismatic", "paper_arm5"};
}

// (name) => path; "paper_arm5" is the paper arm's generated URDF in mjcf/models
inline std::string TestUrdfPath(const std::string& name) {
  if (name == "paper_arm5") return std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.urdf";
  return std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/dynamics/" + name + ".urdf";
}

// a random state: q in [-pi, pi] (prismatic [-0.3, 0.3] m), qd and qdd in [-2, 2]
struct State {
  Eigen::VectorXd q, qd, qdd, tau;
};

inline State RandomState(const Model& model, std::mt19937& rng) {
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), slide(-0.3, 0.3), rate(-2, 2),
      torque(-5, 5);
  const int nv = model.nv();
  State s{Eigen::VectorXd(nv), Eigen::VectorXd(nv), Eigen::VectorXd(nv), Eigen::VectorXd(nv)};
  for (int i = 0; i < nv; ++i) {
    s.q[i] = model.bodies[i].type == JointType::kPrismatic ? slide(rng) : angle(rng);
    s.qd[i] = rate(rng);
    s.qdd[i] = rate(rng);
    s.tau[i] = torque(rng);
  }
  return s;
}

// ||actual - expected|| <= tol * max(||expected||, floor): relative, with a floor for zeros
template <typename A, typename B>
::testing::AssertionResult RelNear(const A& actual, const B& expected, double tol,
                                   double floor = 1e-6) {
  const double err = (actual - expected).norm();
  const double scale = std::max(expected.norm(), floor);
  if (err <= tol * scale) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "relative error " << err / scale << " > " << tol << "\nactual:\n"
         << actual << "\nexpected:\n"
         << expected;
}

}  // namespace armenv::dynamics::testing
