// No allocation in the dynamics calls. This test compiles the library's sources itself with
// EIGEN_RUNTIME_NO_MALLOC (and assertions on), so any Eigen heap allocation inside a call aborts
// the test. (The calls use no standard containers that could allocate.)
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>

#include "env/dynamics/dynamics.h"
#include "env/dynamics/urdf_model.h"
#include "tests/env/dynamics_test_util.h"

namespace armenv::dynamics {
namespace {

// (on) => Eigen heap allocations forbidden
void Forbid(bool on) { Eigen::internal::set_is_malloc_allowed(!on); }

TEST(DynamicsNoAlloc, NoCallAllocates) {
  for (const auto& name : testing::TestUrdfNames()) {
    const Model model = ModelFromUrdfFile(testing::TestUrdfPath(name));
    Data data(model);
    std::mt19937 rng(3);
    auto s = testing::RandomState(model, rng);
    Eigen::MatrixXd wrenches = Eigen::MatrixXd::Ones(6, model.nv());
    const int frame = static_cast<int>(model.frames.size()) - 1;
    Forbid(true);
    ForwardKinematics(model, data, s.q);
    ComputeBodyInertias(model, data);
    ComputeFrameJacobian(model, data, frame);
    ComputeMassMatrix(model, data, s.q);
    ComputeMassMatrixFromJacobians(model, data, s.q);
    ComputeCoriolisMatrix(model, data, s.q, s.qd);
    ComputeGravity(model, data, s.q);
    double e = KineticEnergy(model, data, s.q, s.qd) + PotentialEnergy(model, data, s.q);
    Rnea(model, data, s.q, s.qd, s.qdd);
    Rnea(model, data, s.q, s.qd, s.qdd, &wrenches);
    InverseDynamicsLagrange(model, data, s.q, s.qd, s.qdd);
    bool ok = ForwardDynamics(model, data, s.q, s.qd, s.tau);
    ok &= StepSemiImplicitEuler(model, data, s.q, s.qd, s.tau, 1e-3);
    ok &= StepRk4(model, data, s.q, s.qd, s.tau, 1e-3);
    Forbid(false);
    EXPECT_TRUE(ok);
    EXPECT_TRUE(std::isfinite(e));
  }
}

}  // namespace
}  // namespace armenv::dynamics
