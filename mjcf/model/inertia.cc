#include "mjcf/model/inertia.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "base/io/text_io.h"

namespace armenv::model {

namespace {

constexpr double kPi = 3.14159265358979323846;
// relative tolerance of the symmetry and triangle-inequality checks
constexpr double kCheckRelTol = 1e-9;

// (n) => Gauss-Legendre nodes and weights on [-1, 1], by Newton iteration on P_n.
void GaussLegendre(int n, std::vector<double>* nodes, std::vector<double>* weights) {
  nodes->assign(n, 0.0);
  weights->assign(n, 0.0);
  for (int i = 0; i < (n + 1) / 2; ++i) {
    // Chebyshev-like first guess for the i-th root, then Newton on the three-term recurrence
    double x = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double dp = 0;
    for (int iter = 0; iter < 100; ++iter) {
      double p0 = 1, p1 = x;
      for (int k = 2; k <= n; ++k) {
        double p2 = ((2.0 * k - 1) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1);
      double dx = p1 / dp;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    // recompute the derivative at the converged root for the weight
    double p0 = 1, p1 = x;
    for (int k = 2; k <= n; ++k) {
      double p2 = ((2.0 * k - 1) * x * p1 - (k - 1.0) * p0) / k;
      p0 = p1;
      p1 = p2;
    }
    dp = n * (x * p1 - p0) / (x * x - 1);
    double w = 2 / ((1 - x * x) * dp * dp);
    (*nodes)[i] = -x;
    (*nodes)[n - 1 - i] = x;
    (*weights)[i] = w;
    (*weights)[n - 1 - i] = w;
  }
}

// (axis) => rotation taking the local z axis onto `axis` (identity for z)
Eigen::Matrix3d AxisFromZ(Axis axis) {
  Eigen::Matrix3d r;
  switch (axis) {
    case Axis::kX:  // z -> x, x -> y, y -> z (cyclic, proper rotation)
      r << 0, 0, 1, 1, 0, 0, 0, 1, 0;
      return r;
    case Axis::kY:  // z -> y, y -> x, x -> z
      r << 0, 1, 0, 0, 0, 1, 1, 0, 0;
      return r;
    case Axis::kZ:
    default:
      return Eigen::Matrix3d::Identity();
  }
}

void RequirePositive(double v, const char* what) {
  if (!(std::isfinite(v) && v > 0)) {
    throw std::invalid_argument(std::string(what) + " must be finite and > 0, got " +
                                FormatDouble(v));
  }
}

}  // namespace

MassProperties UniformCylinder(double radius, double height, Axis axis, double density) {
  RequirePositive(radius, "cylinder radius");
  RequirePositive(height, "cylinder height");
  RequirePositive(density, "density");
  MassProperties out;
  out.mass = density * kPi * radius * radius * height;
  // axial and transverse moments (Eq. 17-18), axis along `axis`
  const double axial = 0.5 * out.mass * radius * radius;
  const double transverse = out.mass * (3 * radius * radius + height * height) / 12.0;
  out.inertia = Eigen::Vector3d::Constant(transverse).asDiagonal();
  out.inertia(static_cast<int>(axis), static_cast<int>(axis)) = axial;
  return out;
}

MassProperties UniformBox(const Eigen::Vector3d& size, double density) {
  RequirePositive(size.x(), "box size x");
  RequirePositive(size.y(), "box size y");
  RequirePositive(size.z(), "box size z");
  RequirePositive(density, "density");
  MassProperties out;
  out.mass = density * size.prod();
  const Eigen::Vector3d sq = size.cwiseProduct(size);
  out.inertia.diagonal() << out.mass * (sq.y() + sq.z()) / 12.0,
      out.mass * (sq.x() + sq.z()) / 12.0, out.mass * (sq.x() + sq.y()) / 12.0;
  return out;
}

MassProperties UniformSphere(double radius, double density) {
  RequirePositive(radius, "sphere radius");
  RequirePositive(density, "density");
  MassProperties out;
  out.mass = density * 4.0 / 3.0 * kPi * radius * radius * radius;
  out.inertia = Eigen::Matrix3d::Identity() * (0.4 * out.mass * radius * radius);
  return out;
}

Eigen::Matrix3d ShiftInertia(const Eigen::Matrix3d& inertia_com, double mass,
                             const Eigen::Vector3d& offset) {
  return inertia_com +
         mass * (offset.squaredNorm() * Eigen::Matrix3d::Identity() - offset * offset.transpose());
}

Eigen::Matrix3d RotateInertia(const Eigen::Matrix3d& rotation, const Eigen::Matrix3d& inertia) {
  Eigen::Matrix3d out = rotation * inertia * rotation.transpose();
  // keep the tensor exactly symmetric despite rounding
  return 0.5 * (out + out.transpose());
}

MassProperties Transform(const Eigen::Isometry3d& pose, const MassProperties& body) {
  MassProperties out;
  out.mass = body.mass;
  out.com = pose * body.com;
  out.inertia = RotateInertia(pose.linear(), body.inertia);
  return out;
}

MassProperties Combine(const MassProperties& a, const MassProperties& b) {
  MassProperties out;
  out.mass = a.mass + b.mass;
  if (out.mass <= 0) return out;
  out.com = (a.mass * a.com + b.mass * b.com) / out.mass;
  // shift each part's inertia from its own com to the composite com, then add
  out.inertia = ShiftInertia(a.inertia, a.mass, out.com - a.com) +
                ShiftInertia(b.inertia, b.mass, out.com - b.com);
  return out;
}

Eigen::Matrix3d InertiaAboutOrigin(const MassProperties& body) {
  return ShiftInertia(body.inertia, body.mass, body.com);
}

std::string CheckMassProperties(const MassProperties& body) {
  // mass
  if (!std::isfinite(body.mass) || body.mass <= 0) {
    return "mass must be finite and > 0, got " + FormatDouble(body.mass);
  }
  if (!body.com.allFinite()) return "centre of mass is not finite";
  const Eigen::Matrix3d& inertia = body.inertia;
  if (!inertia.allFinite()) return "inertia tensor is not finite";
  // symmetry
  const double scale = std::max(inertia.cwiseAbs().maxCoeff(), 1e-300);
  if ((inertia - inertia.transpose()).cwiseAbs().maxCoeff() > kCheckRelTol * scale) {
    return "inertia tensor is not symmetric";
  }
  // positive definite: the smallest principal moment must be > 0
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (inertia + inertia.transpose()));
  const Eigen::Vector3d m = eig.eigenvalues();  // ascending
  if (!(m(0) > 0)) {
    return "inertia tensor is not positive definite (principal moments " +
           FormatDoubles(m.data(), 3, ", ") + ")";
  }
  // triangle inequality on the principal moments: the two smallest sum to at least the largest
  if (m(0) + m(1) < m(2) * (1 - kCheckRelTol)) {
    return "principal moments " + FormatDoubles(m.data(), 3, ", ") +
           " violate the triangle inequality (A + B >= C)";
  }
  return "";
}

MassProperties IntegrateMassProperties(const Region& region, const DensityFn& density, int points) {
  points = std::clamp(points, 2, 64);
  std::vector<double> nodes, weights;
  GaussLegendre(points, &nodes, &weights);

  // sample the integrand (1, x, x xᵀ) weighted by ρ(x)·dV at every quadrature point
  double mass = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // ∫ρ x xᵀ dV
  auto accumulate = [&](const Eigen::Vector3d& x, double dv) {
    const double rho = density(x);
    if (!std::isfinite(rho) || rho < 0) {
      throw std::invalid_argument("density must be finite and >= 0, got " + FormatDouble(rho));
    }
    mass += rho * dv;
    first += rho * dv * x;
    second += rho * dv * x * x.transpose();
  };

  // map a node t in [-1, 1] to [lo, hi]
  auto map = [](double t, double lo, double hi) { return 0.5 * (hi - lo) * t + 0.5 * (hi + lo); };
  switch (region.kind) {
    case Region::Kind::kBox: {
      RequirePositive(region.size.x(), "box size x");
      RequirePositive(region.size.y(), "box size y");
      RequirePositive(region.size.z(), "box size z");
      const Eigen::Vector3d h = 0.5 * region.size;
      const double jac = h.prod();
      for (int i = 0; i < points; ++i)
        for (int j = 0; j < points; ++j)
          for (int k = 0; k < points; ++k) {
            Eigen::Vector3d x(nodes[i] * h.x(), nodes[j] * h.y(), nodes[k] * h.z());
            accumulate(x, weights[i] * weights[j] * weights[k] * jac);
          }
      break;
    }
    case Region::Kind::kCylinder: {
      RequirePositive(region.radius, "cylinder radius");
      RequirePositive(region.height, "cylinder height");
      const Eigen::Matrix3d to_axis = AxisFromZ(region.axis);
      // (r, φ, z) with dV = r dr dφ dz; φ is periodic, so a uniform rule is exact for it
      const int nphi = 2 * points;
      for (int i = 0; i < points; ++i) {
        const double r = map(nodes[i], 0, region.radius);
        for (int k = 0; k < points; ++k) {
          const double z = map(nodes[k], -0.5 * region.height, 0.5 * region.height);
          for (int p = 0; p < nphi; ++p) {
            const double phi = 2 * kPi * (p + 0.5) / nphi;
            const double dv = weights[i] * 0.5 * region.radius * r * weights[k] * 0.5 *
                              region.height * (2 * kPi / nphi);
            accumulate(to_axis * Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z), dv);
          }
        }
      }
      break;
    }
    case Region::Kind::kSphere: {
      RequirePositive(region.radius, "sphere radius");
      // (r, θ, φ) with dV = r² sinθ dr dθ dφ; integrate over u = cosθ in [-1, 1] instead
      const int nphi = 2 * points;
      for (int i = 0; i < points; ++i) {
        const double r = map(nodes[i], 0, region.radius);
        for (int j = 0; j < points; ++j) {
          const double u = nodes[j];
          const double s = std::sqrt(std::max(0.0, 1 - u * u));
          for (int p = 0; p < nphi; ++p) {
            const double phi = 2 * kPi * (p + 0.5) / nphi;
            const double dv =
                weights[i] * 0.5 * region.radius * r * r * weights[j] * (2 * kPi / nphi);
            accumulate(Eigen::Vector3d(r * s * std::cos(phi), r * s * std::sin(phi), r * u), dv);
          }
        }
      }
      break;
    }
  }

  // Eq. 8 for the com; Eq. 10-15 give I = ∫ρ(|x|² 1 − x xᵀ), then shift to the com
  MassProperties out;
  out.mass = mass;
  if (mass <= 0) return out;
  out.com = first / mass;
  const Eigen::Matrix3d about_origin = second.trace() * Eigen::Matrix3d::Identity() - second;
  out.inertia = ShiftInertia(about_origin, -mass, out.com);
  return out;
}

}  // namespace armenv::model
