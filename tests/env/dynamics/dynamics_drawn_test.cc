// Arms drawn from the paper arm's spec (mjcf/model/spec_draw.h) go through the whole pipeline:
// each drawn link's LinkMassProperties are those of its drawn shapes (closed forms), MuJoCo's
// model compiled from the drawn URDF (urdf2mjcf) has those masses, centres of mass and inertias,
// and the dynamics library's inverse dynamics on the drawn URDF matches MuJoCo's.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "base/mujoco/mujoco_handles.h"
#include "env/dynamics/dynamics.h"
#include "env/dynamics/urdf_model.h"
#include "mjcf/convert/convert.h"
#include "mjcf/model/spec.h"
#include "mjcf/model/spec_draw.h"
#include "mjcf/model/urdf_writer.h"

namespace armenv::dynamics {
namespace {

// relative agreement of masses and inertias through URDF text (round-trip numbers) and MuJoCo
constexpr double kMassTol = 1e-12;
// relative, as the dynamics cross-checks use (dynamics_mujoco_test.cc)
constexpr double kMujocoAgree = 1e-8;
constexpr int kStates = 10;

const std::string kSpec = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.yaml";
const char* kDraws = R"(dh_a: {scale: {uniform: [0.9, 1.1]}}
dh_d: {offset: {normal: [0, 0.02], clip: [-0.05, 0.05]}, joints: [base_link_link_01]}
shape_size: {scale: {uniform: [0.9, 1.1]}}
density: {scale: {log_uniform: [0.8, 1.25]}}
)";

// (shape) => its mass from its drawn numbers by the closed forms
double ClosedFormMass(const model::ShapeSpec& s) {
  if (s.mass) return *s.mass;
  const double rho = *s.density;
  switch (s.kind) {
    case model::ShapeKind::kCylinder:
      return rho * M_PI * s.radius * s.radius * s.height;
    case model::ShapeKind::kBox:
      return rho * s.size.x() * s.size.y() * s.size.z();
    case model::ShapeKind::kSphere:
      return rho * 4.0 / 3.0 * M_PI * std::pow(s.radius, 3);
    default:
      return 0;
  }
}

TEST(DynamicsDrawn, DrawnArmsAgreeAlongThePipeline) {
  InitMujoco();
  const model::RobotSpec spec = model::LoadSpecFile(kSpec);
  const model::SpecDraws draws = model::ParseSpecDraws(kDraws, "draws.yaml");
  std::mt19937_64 rng(9);
  for (uint64_t seed : {1u, 2u, 3u}) {
    std::vector<model::DrawnValue> values;
    const model::RobotSpec drawn = model::DrawSpec(spec, draws, seed, &values);
    ASSERT_FALSE(values.empty());
    // reproducible, and another seed draws another arm
    EXPECT_EQ(model::DrawSpec(spec, draws, seed).joints[1].dh.a, drawn.joints[1].dh.a);
    EXPECT_NE(model::DrawSpec(spec, draws, seed + 10).joints[1].dh.a, drawn.joints[1].dh.a);
    const std::string urdf = model::SpecToUrdf(drawn);

    // MuJoCo's model of the drawn URDF, through the converter (fixed tool fused)
    convert::ConvertOptions options;
    options.fuse_fixed = true;
    options.actuators = convert::ActuatorPolicy::kNone;
    options.sensors = false;
    options.use_ros_package_path = false;
    ModelPtr m = LoadModelString(convert::ConvertUrdfString(urdf, "drawn.urdf", ".", options).mjcf,
                                 "drawn.xml");
    m->opt.disableflags |= mjDSBL_CONSTRAINT | mjDSBL_CONTACT | mjDSBL_LIMIT;
    for (size_t i = 0; i < drawn.links.size(); ++i) {
      const model::LinkSpec& link = drawn.links[i];
      if (link.shapes.empty()) continue;
      const model::MassProperties mp = model::LinkMassProperties(link);
      double closed = 0;
      for (const auto& s : link.shapes) closed += ClosedFormMass(s);
      EXPECT_NEAR(mp.mass, closed, kMassTol * closed) << link.name;
      const int b = mj_name2id(m.get(), mjOBJ_BODY, link.name.c_str());
      ASSERT_GT(b, 0) << link.name;
      EXPECT_NEAR(m->body_mass[b], mp.mass, kMassTol * mp.mass) << link.name;
      // the centre of mass in the URDF link frame, and the principal moments
      const Eigen::Vector3d com = model::DhFrameInUrdfLink(drawn, static_cast<int>(i)) * mp.com;
      for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(m->body_ipos[3 * b + a], com[a], 1e-12) << link.name;
      }
      Eigen::Vector3d principal =
          Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(mp.inertia).eigenvalues();
      std::vector<double> ours(principal.data(), principal.data() + 3);
      std::vector<double> mj(m->body_inertia + 3 * b, m->body_inertia + 3 * b + 3);
      std::sort(ours.begin(), ours.end());
      std::sort(mj.begin(), mj.end());
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(mj[a], ours[a], 1e-10 * ours[2]) << link.name;
    }

    // inverse dynamics: ours on the URDF against mj_inverse on MuJoCo's model
    const Model ours = ModelFromUrdfString(urdf, "drawn.urdf");
    ASSERT_EQ(ours.nv(), m->nv);
    std::vector<int> dof;
    for (int i = 0; i < ours.nv(); ++i) {
      const int j = mj_name2id(m.get(), mjOBJ_JOINT, ours.bodies[i].joint_name.c_str());
      ASSERT_GE(j, 0);
      dof.push_back(m->jnt_dofadr[j]);
    }
    DataPtr d = MakeData(m.get());
    Data data(ours);
    std::uniform_real_distribution<double> u(-1.5, 1.5);
    for (int n = 0; n < kStates; ++n) {
      Eigen::VectorXd q(ours.nv()), qd(ours.nv()), qdd(ours.nv());
      for (int i = 0; i < ours.nv(); ++i) {
        q[i] = u(rng);
        qd[i] = u(rng);
        qdd[i] = u(rng);
        d->qpos[dof[i]] = q[i];
        d->qvel[dof[i]] = qd[i];
        d->qacc[dof[i]] = qdd[i];
      }
      mj_inverse(m.get(), d.get());
      Rnea(ours, data, q, qd, qdd);
      for (int i = 0; i < ours.nv(); ++i) {
        // mj_inverse subtracts the passive damping force; ours is the rigid-body torque
        const double tau_mj = d->qfrc_inverse[dof[i]];
        const double tau = data.tau[i] + ours.bodies[i].damping * qd[i];
        EXPECT_NEAR(tau, tau_mj, kMujocoAgree * (1 + std::abs(tau_mj))) << "seed " << seed;
      }
    }
  }
}

TEST(DynamicsDrawn, BadDrawsNameTheirLine) {
  const model::RobotSpec spec = model::LoadSpecFile(kSpec);
  EXPECT_THROW((void)model::ParseSpecDraws("dh_q: {scale: {uniform: [1, 2]}}\n", "d.yaml"),
               std::invalid_argument);
  // a key given twice is refused, not "the last one wins"
  try {
    (void)model::ParseSpecDraws(
        "dh_a: {scale: {uniform: [1, 2]}}\ndh_a: {scale: {uniform: [3, 4]}}\n", "d.yaml");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "d.yaml:2: duplicate key 'dh_a' (first at line 1)");
  }
  try {
    (void)model::DrawSpec(
        spec,
        model::ParseSpecDraws("\ndh_a: {scale: {uniform: [1, 2]}, joints: [nope]}\n", "d.yaml"), 0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("d.yaml:2: dh_a: unknown joint 'nope'"), std::string::npos)
        << e.what();
  }
  try {
    (void)model::DrawSpec(
        spec, model::ParseSpecDraws("density: {value: {uniform: [-2, -1]}}\n", "d.yaml"), 0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("must be > 0"), std::string::npos) << e.what();
  }
  // the entry body is the env's randomize reader (model::ReadDrawEntry): the same messages
  auto expect_error = [](const std::string& yaml, const std::string& needle) {
    try {
      (void)model::ParseSpecDraws(yaml, "d.yaml");
      ADD_FAILURE() << "accepted: " << yaml;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error("dh_a: {scale: {uniform: [1, 2]}, joints: [j1, j1]}\n",
               "d.yaml:1: dh_a.joints: 'j1' given twice");
  expect_error("density: {scale: {uniform: [1, 2]}, joints: [j1]}\n",
               "unknown key 'density.joints'");
  expect_error("dh_d: {joints: [j1]}\n", "d.yaml:1: dh_d: exactly one of scale, offset, value");
  expect_error("shape_size: {scale: {uniform: [1, 2]}, links: []}\n",
               "shape_size.links must be a non-empty list of names");
}

}  // namespace
}  // namespace armenv::dynamics
