// Inertia of primitives against their closed forms and against the numerical integrator, the
// parallel-axis shift, rotations and the validity checks.
#include "mjcf/model/inertia.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace armenv::model {
namespace {

constexpr double kPi = 3.14159265358979323846;
// closed forms evaluated two ways agree to rounding
constexpr double kClosedFormTol = 1e-12;
// Gauss-Legendre quadrature of a uniform density is exact up to rounding (relative)
constexpr double kQuadratureRelTol = 1e-10;

void ExpectNear(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, double tol) {
  EXPECT_LE((a - b).cwiseAbs().maxCoeff(), tol) << "a =\n" << a << "\nb =\n" << b;
}

TEST(InertiaTest, CylinderMatchesEq16To18) {
  const double r = 0.15, h = 0.8, rho = 1024;
  const MassProperties c = UniformCylinder(r, h, Axis::kZ, rho);
  const double m = rho * kPi * r * r * h;
  EXPECT_NEAR(c.mass, m, kClosedFormTol * m);
  EXPECT_NEAR(c.mass, 57.906, 5e-4);  // the paper's Table 5 mass of links 2-4
  EXPECT_NEAR(c.inertia(2, 2), 0.5 * m * r * r, kClosedFormTol);
  EXPECT_NEAR(c.inertia(0, 0), m * (3 * r * r + h * h) / 12, kClosedFormTol);
  EXPECT_NEAR(c.inertia(1, 1), m * (3 * r * r + h * h) / 12, kClosedFormTol);
  EXPECT_TRUE(c.com.isZero());
  // the axis argument puts the axial moment on that axis
  const MassProperties cx = UniformCylinder(r, h, Axis::kX, rho);
  EXPECT_NEAR(cx.inertia(0, 0), 0.5 * m * r * r, kClosedFormTol);
  EXPECT_NEAR(cx.inertia(2, 2), m * (3 * r * r + h * h) / 12, kClosedFormTol);
}

TEST(InertiaTest, BoxAndSphereClosedForms) {
  const MassProperties cube = UniformBox(Eigen::Vector3d(1, 1, 1), 1024);
  EXPECT_NEAR(cube.mass, 1024, kClosedFormTol);
  EXPECT_NEAR(cube.inertia(0, 0), 1024.0 / 6, kClosedFormTol);  // Table 5: 170.667
  const MassProperties box = UniformBox(Eigen::Vector3d(0.2, 0.4, 0.6), 7);
  const double m = 7 * 0.2 * 0.4 * 0.6;
  EXPECT_NEAR(box.inertia(0, 0), m * (0.16 + 0.36) / 12, kClosedFormTol);
  EXPECT_NEAR(box.inertia(1, 1), m * (0.04 + 0.36) / 12, kClosedFormTol);
  EXPECT_NEAR(box.inertia(2, 2), m * (0.04 + 0.16) / 12, kClosedFormTol);
  const MassProperties s = UniformSphere(0.3, 5);
  const double ms = 5 * 4.0 / 3 * kPi * 0.027;
  EXPECT_NEAR(s.mass, ms, kClosedFormTol);
  EXPECT_NEAR(s.inertia(1, 1), 0.4 * ms * 0.09, kClosedFormTol);
}

TEST(InertiaTest, NonPositiveDimensionsThrow) {
  EXPECT_THROW(UniformCylinder(0, 1, Axis::kZ, 1), std::invalid_argument);
  EXPECT_THROW(UniformCylinder(1, -1, Axis::kZ, 1), std::invalid_argument);
  EXPECT_THROW(UniformBox(Eigen::Vector3d(1, 0, 1), 1), std::invalid_argument);
  EXPECT_THROW(UniformSphere(1, NAN), std::invalid_argument);
}

TEST(InertiaTest, IntegratorMatchesClosedFormsForUniformDensity) {
  const auto uniform = [](const Eigen::Vector3d&) { return 1024.0; };
  struct Case {
    Region region;
    MassProperties expected;
  };
  std::vector<Case> cases;
  Region cyl;
  cyl.kind = Region::Kind::kCylinder;
  cyl.radius = 0.15;
  cyl.height = 0.8;
  for (Axis axis : {Axis::kX, Axis::kY, Axis::kZ}) {
    cyl.axis = axis;
    cases.push_back({cyl, UniformCylinder(0.15, 0.8, axis, 1024)});
  }
  Region box;
  box.kind = Region::Kind::kBox;
  box.size = Eigen::Vector3d(1, 0.5, 0.25);
  cases.push_back({box, UniformBox(box.size, 1024)});
  Region sph;
  sph.kind = Region::Kind::kSphere;
  sph.radius = 0.4;
  cases.push_back({sph, UniformSphere(0.4, 1024)});
  for (const auto& c : cases) {
    const MassProperties got = IntegrateMassProperties(c.region, uniform, 12);
    EXPECT_NEAR(got.mass, c.expected.mass, kQuadratureRelTol * c.expected.mass);
    EXPECT_LE(got.com.norm(), 1e-12);
    ExpectNear(got.inertia, c.expected.inertia,
               kQuadratureRelTol * c.expected.inertia.cwiseAbs().maxCoeff());
  }
}

TEST(InertiaTest, IntegratorHandlesLinearDensityGradient) {
  // box [-L/2, L/2]³ with ρ = ρ0 (1 + k x): m = ρ0 L³, com_x = k L² / 12 (odd moments of x)
  const double rho0 = 100, k = 0.8, edge = 0.5;
  Region box;
  box.kind = Region::Kind::kBox;
  box.size = Eigen::Vector3d::Constant(edge);
  const MassProperties got = IntegrateMassProperties(
      box, [&](const Eigen::Vector3d& x) { return rho0 * (1 + k * x.x()); }, 8);
  const double m = rho0 * edge * edge * edge;
  EXPECT_NEAR(got.mass, m, kQuadratureRelTol * m);
  EXPECT_NEAR(got.com.x(), k * edge * edge / 12, 1e-12);
  EXPECT_NEAR(got.com.y(), 0, 1e-12);
  // Ixx about the com is unaffected by a gradient along x: m (y² + z²) averages = m L²/6
  EXPECT_NEAR(got.inertia(0, 0), m * edge * edge / 6, kQuadratureRelTol * m);
  // Iyy about the origin = ∫ρ(x² + z²) = m L²/6 (the k x³ term vanishes); shift by com_x
  const double iyy_origin = m * edge * edge / 6;
  EXPECT_NEAR(got.inertia(1, 1), iyy_origin - m * got.com.x() * got.com.x(), kQuadratureRelTol * m);
  EXPECT_EQ(CheckMassProperties(got), "");
}

TEST(InertiaTest, IntegratorCylinderRadialDensity) {
  // ρ = c r² on a z-cylinder: m = c π R⁴ h / 2, Izz = c π R⁶ h / 3
  const double c = 50, radius = 0.2, height = 0.3;
  Region cyl;
  cyl.kind = Region::Kind::kCylinder;
  cyl.radius = radius;
  cyl.height = height;
  const MassProperties got = IntegrateMassProperties(
      cyl, [&](const Eigen::Vector3d& x) { return c * (x.x() * x.x() + x.y() * x.y()); }, 8);
  const double m = c * kPi * std::pow(radius, 4) * height / 2;
  EXPECT_NEAR(got.mass, m, kQuadratureRelTol * m);
  EXPECT_NEAR(got.inertia(2, 2), c * kPi * std::pow(radius, 6) * height / 3, kQuadratureRelTol * m);
}

TEST(InertiaTest, IntegratorRejectsNegativeDensity) {
  Region sph;
  sph.kind = Region::Kind::kSphere;
  sph.radius = 1;
  EXPECT_THROW(IntegrateMassProperties(sph, [](const Eigen::Vector3d&) { return -1.0; }),
               std::invalid_argument);
}

TEST(InertiaTest, ParallelAxisGivesTable5CylinderAboutItsEnd) {
  // Table 5 convention: about the link frame at the cylinder's end -> 12.679 for links 2-4
  const MassProperties c = UniformCylinder(0.15, 0.8, Axis::kZ, 1024);
  const Eigen::Matrix3d at_end = ShiftInertia(c.inertia, c.mass, Eigen::Vector3d(0, 0, 0.4));
  EXPECT_NEAR(at_end(0, 0), 12.679, 5e-4);
  EXPECT_NEAR(at_end(1, 1), 12.679, 5e-4);
  EXPECT_NEAR(at_end(2, 2), 0.651, 5e-4);
  // shifting off-axis creates the products of inertia -m x y
  const Eigen::Matrix3d off = ShiftInertia(c.inertia, c.mass, Eigen::Vector3d(0.1, 0.2, 0));
  EXPECT_NEAR(off(0, 1), -c.mass * 0.02, kClosedFormTol * c.mass);
}

TEST(InertiaTest, RotationAndCombinePreserveInvariants) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const MassProperties box = UniformBox(Eigen::Vector3d(0.3, 0.5, 0.9), 10);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized())
                        .toRotationMatrix();
    pose.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
    const MassProperties moved = Transform(pose, box);
    // the trace and the eigenvalues are invariant under rotation
    EXPECT_NEAR(moved.inertia.trace(), box.inertia.trace(), kClosedFormTol);
    EXPECT_EQ(CheckMassProperties(moved), "");
    // a body split into two halves recombines to the whole
    const MassProperties half_a = Transform(pose, [] {
      MassProperties h = UniformBox(Eigen::Vector3d(0.3, 0.5, 0.45), 10);
      h.com = Eigen::Vector3d(0, 0, -0.225);
      return h;
    }());
    const MassProperties half_b = Transform(pose, [] {
      MassProperties h = UniformBox(Eigen::Vector3d(0.3, 0.5, 0.45), 10);
      h.com = Eigen::Vector3d(0, 0, 0.225);
      return h;
    }());
    const MassProperties whole = Combine(half_a, half_b);
    EXPECT_NEAR(whole.mass, moved.mass, kClosedFormTol);
    EXPECT_LE((whole.com - moved.com).norm(), kClosedFormTol);
    ExpectNear(whole.inertia, moved.inertia, kClosedFormTol);
  }
}

TEST(InertiaTest, ValidityChecks) {
  MassProperties body = UniformBox(Eigen::Vector3d(1, 2, 3), 1);
  EXPECT_EQ(CheckMassProperties(body), "");
  MassProperties bad = body;
  bad.mass = 0;
  EXPECT_NE(CheckMassProperties(bad).find("mass"), std::string::npos);
  bad = body;
  bad.inertia(0, 0) = -1;
  EXPECT_NE(CheckMassProperties(bad).find("positive definite"), std::string::npos);
  bad = body;
  bad.inertia.diagonal() << 1, 1, 3;  // 1 + 1 < 3
  EXPECT_NE(CheckMassProperties(bad).find("triangle"), std::string::npos);
  bad = body;
  bad.inertia(0, 1) = 0.1;  // not symmetric
  EXPECT_NE(CheckMassProperties(bad).find("symmetric"), std::string::npos);
  bad = body;
  bad.inertia(2, 2) = NAN;
  EXPECT_NE(CheckMassProperties(bad).find("finite"), std::string::npos);
}

}  // namespace
}  // namespace armenv::model
