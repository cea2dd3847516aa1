#include "mjcf/model/table.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>

#include "base/io/text_io.h"
#include "base/kinematics/dh.h"

namespace armenv::model {

namespace {

constexpr double kPi = 3.14159265358979323846;

// (value, digits) => fixed-point text, locale-independent, correct at any magnitude
std::string Fixed(double v, int digits) { return FormatFixed(v, digits); }

// half a unit of the last printed decimal, plus rounding slack
double PrintTolerance(int decimals) { return 0.5 * std::pow(10.0, -decimals) * (1 + 1e-9); }

Eigen::Vector3d Sorted(Eigen::Vector3d v) {
  std::sort(v.data(), v.data() + 3);
  return v;
}

Eigen::Vector3d PrincipalMoments(const Eigen::Matrix3d& inertia) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inertia);
  return eig.eigenvalues();  // ascending
}

bool SameMoments(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol) {
  return (a - b).cwiseAbs().maxCoeff() <= tol;
}

// (link) => the uniform density of its shapes, if they all share one
std::optional<double> UniformDensity(const LinkSpec& link) {
  std::optional<double> rho;
  for (const auto& s : link.shapes) {
    if (!s.density) return std::nullopt;
    if (rho && *rho != *s.density) return std::nullopt;
    rho = s.density;
  }
  return rho;
}

std::string Moments(const Eigen::Vector3d& m, int digits) {
  return Fixed(m(0), digits) + ", " + Fixed(m(1), digits) + ", " + Fixed(m(2), digits);
}

}  // namespace

std::vector<LinkInertiaRow> LinkInertiaTable(const RobotSpec& spec) {
  std::vector<LinkInertiaRow> rows;
  for (const auto& link : spec.links) {
    LinkInertiaRow row;
    row.name = link.name;
    row.props = LinkMassProperties(link);
    row.inertia_origin = InertiaAboutOrigin(row.props);
    rows.push_back(row);
  }
  return rows;
}

CylinderFit FitUniformCylinder(double mass, double density, const Eigen::Vector3d& printed,
                               int decimals) {
  const double tol = PrintTolerance(decimals);
  const Eigen::Vector3d p = Sorted(printed);
  // candidates for the axial moment: the odd one out if two are equal, else each in turn
  std::vector<int> axial_candidates;
  if (std::abs(p(0) - p(1)) <= 2 * tol && std::abs(p(1) - p(2)) > 2 * tol) {
    axial_candidates = {2};
  } else if (std::abs(p(1) - p(2)) <= 2 * tol && std::abs(p(0) - p(1)) > 2 * tol) {
    axial_candidates = {0};
  } else {
    axial_candidates = {0, 1, 2};
  }
  CylinderFit best;
  double best_error = INFINITY;
  const double volume = mass / density;
  for (int a : axial_candidates) {
    CylinderFit fit;
    fit.axial = p(a);
    fit.printed_transverse = p(a == 2 ? 1 : 2);
    fit.radius = std::sqrt(2 * fit.axial / mass);
    fit.height = volume / (kPi * fit.radius * fit.radius);
    // (mass, axial) => transverse moments about the centre and about an end
    auto transverse = [&](double m, double axial, double* centre, double* end) {
      const double r2 = 2 * axial / m, h = m / density / (kPi * r2);
      *centre = m * (3 * r2 + h * h) / 12;
      *end = *centre + m * h * h / 4;
    };
    transverse(mass, fit.axial, &fit.transverse_centre, &fit.transverse_end);
    // the printed mass and axial moment are rounded: the cylinder is possible when the printed
    // transverse moment lies within what the rounding intervals allow
    double lo_c = INFINITY, hi_c = -INFINITY, lo_e = INFINITY, hi_e = -INFINITY;
    for (double dm : {-tol, tol}) {
      for (double da : {-tol, tol}) {
        double c = 0, e = 0;
        transverse(mass + dm, std::max(fit.axial + da, 1e-300), &c, &e);
        lo_c = std::min(lo_c, c), hi_c = std::max(hi_c, c);
        lo_e = std::min(lo_e, e), hi_e = std::max(hi_e, e);
      }
    }
    const double t = fit.printed_transverse;
    fit.possible = (t >= lo_c - tol && t <= hi_c + tol) || (t >= lo_e - tol && t <= hi_e + tol);
    const double error =
        std::min(std::abs(fit.transverse_centre - t), std::abs(fit.transverse_end - t));
    if (error < best_error) {
      best_error = error;
      best = fit;
    }
  }
  return best;
}

std::vector<ReferenceCheck> CheckReferences(const RobotSpec& spec) {
  std::vector<ReferenceCheck> checks;
  for (const auto& link : spec.links) {
    if (!link.reference) continue;
    const ReferenceRow& row = *link.reference;
    ReferenceCheck c;
    c.link = link.name;
    c.row = row;
    const MassProperties mp = LinkMassProperties(link);
    const Eigen::Matrix3d inertia =
        row.about == ReferenceRow::About::kCom ? mp.inertia : InertiaAboutOrigin(mp);
    c.mass = mp.mass;
    c.moments = PrincipalMoments(inertia);
    const double tol = PrintTolerance(row.decimals);
    const int dp = row.decimals;
    const std::string about =
        row.about == ReferenceRow::About::kCom ? "about the com" : "about the link frame";
    if (row.mass) c.mass_matches = std::abs(mp.mass - *row.mass) <= tol;
    if (row.principal) {
      c.printed = Sorted(*row.principal);
      c.inertia_matches = SameMoments(c.moments, c.printed, tol);
    }

    // the row's inertia fits our shape but not its own printed mass
    if (row.mass && row.principal && !c.mass_matches && c.inertia_matches) {
      const Eigen::Vector3d scaled = c.moments * (*row.mass / mp.mass);
      c.findings.push_back("the printed inertia (" + Moments(c.printed, dp) + ") fits mass " +
                           Fixed(mp.mass, dp) + " of the shape, not the printed mass " +
                           Fixed(*row.mass, dp) + ", which would give " + Moments(scaled, dp));
    }
    // the row's inertia is not our shape's: is it any uniform cylinder at all?
    const std::optional<double> rho = UniformDensity(link);
    if (row.mass && row.principal && !c.inertia_matches && rho) {
      const CylinderFit fit = FitUniformCylinder(*row.mass, *rho, *row.principal, row.decimals);
      if (!fit.possible) {
        c.findings.push_back("no uniform cylinder of density " + FormatDouble(*rho) + " and mass " +
                             Fixed(*row.mass, dp) + " has the printed moments (" +
                             Moments(c.printed, dp) + "): an axial moment of " +
                             Fixed(fit.axial, dp) + " needs radius " + Fixed(fit.radius, 4) +
                             " m, the volume m/rho then leaves height " + Fixed(fit.height, 4) +
                             " m, whose transverse moment is " + Fixed(fit.transverse_centre, dp) +
                             " about its centre and " + Fixed(fit.transverse_end, dp) +
                             " about an end, not " + Fixed(fit.printed_transverse, dp));
      }
    }
    if (row.mass && !c.mass_matches && !c.inertia_matches) {
      c.findings.push_back("our shape's mass " + Fixed(mp.mass, dp) + " differs from the printed " +
                           Fixed(*row.mass, dp) + " and its moments " + about + " (" +
                           Moments(c.moments, dp) + ") differ from the printed (" +
                           Moments(c.printed, dp) + ")");
    } else if (!c.inertia_matches && row.principal) {
      c.findings.push_back("our moments " + about + " (" + Moments(c.moments, dp) +
                           ") differ from the printed (" + Moments(c.printed, dp) + ")");
    }
    checks.push_back(c);
  }
  return checks;
}

namespace {

// (chain, link mass properties (n + 1), gravity, q (n)) => static gravity torques (n), in one
// pass: τ = −Σ_j J_v(c_j)ᵀ m_j g over the links j beyond each joint i, which for a revolute
// joint about z_i through o_i is −(z_i × (Σ m_j c_j − M_i o_i))·g with M_i = Σ m_j, and for a
// prismatic one −M_i z_i·g: suffix sums make it linear in the joints
Eigen::VectorXd GravityTorquesOf(const kinematics::DhChain& chain,
                                 const std::vector<MassProperties>& links,
                                 const Eigen::Vector3d& gravity, const Eigen::VectorXd& q) {
  const int n = chain.size();
  const std::vector<Eigen::Isometry3d> frames = kinematics::LinkFrames(chain, q);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(n);
  double mass = 0;                                   // M_i, kg
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  // Σ m_j c_j, kg·m
  for (int i = n - 1; i >= 0; --i) {
    const MassProperties& mp = links[i + 1];
    mass += mp.mass;
    moment += mp.mass * (frames[i + 1] * mp.com);
    const Eigen::Vector3d z = frames[i].linear().col(2);
    if (chain.joints[i].prismatic) {
      tau(i) = -mass * z.dot(gravity);
    } else {
      tau(i) = -z.cross(moment - mass * frames[i].translation()).dot(gravity);
    }
  }
  return tau;
}

std::vector<MassProperties> LinkProperties(const RobotSpec& spec) {
  std::vector<MassProperties> out;
  out.reserve(spec.links.size());
  for (const auto& link : spec.links) out.push_back(LinkMassProperties(link));
  // a gripper's fingers (closed) ride on the tool link, at the tool point in its DH axes
  if (spec.gripper) {
    Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
    at.translation() = spec.tool->xyz;
    MassProperties& carrier = out[spec.tool->link_index];
    for (bool left : {true, false}) {
      carrier = Combine(carrier, Transform(at, LinkMassProperties(GripperFingerLink(spec, left))));
    }
  }
  return out;
}

}  // namespace

Eigen::VectorXd GravityTorques(const RobotSpec& spec, const Eigen::VectorXd& q) {
  return GravityTorquesOf(ChainFromSpec(spec), LinkProperties(spec), spec.gravity, q);
}

std::vector<GravityLoad> WorstGravityLoads(const RobotSpec& spec, int samples, unsigned seed) {
  const int n = static_cast<int>(spec.joints.size());
  std::vector<GravityLoad> loads(n);
  for (int i = 0; i < n; ++i) {
    loads[i].joint = spec.joints[i].name;
    loads[i].effort_limit = spec.joints[i].effort;
    loads[i].worst_q = Eigen::VectorXd::Zero(n);
  }
  std::mt19937 rng(seed);
  const kinematics::DhChain chain = ChainFromSpec(spec);
  const std::vector<MassProperties> links = LinkProperties(spec);
  auto consider = [&](const Eigen::VectorXd& q) {
    const Eigen::VectorXd tau = GravityTorquesOf(chain, links, spec.gravity, q);
    for (int i = 0; i < n; ++i) {
      if (std::abs(tau(i)) > loads[i].worst) {
        loads[i].worst = std::abs(tau(i));
        loads[i].worst_q = q;
      }
    }
  };
  consider(Eigen::VectorXd::Zero(n));
  for (int s = 0; s < samples; ++s) {
    Eigen::VectorXd q(n);
    for (int i = 0; i < n; ++i) {
      const JointSpec& j = spec.joints[i];
      double lo = j.lower, hi = j.upper;
      if (j.type == JointType::kContinuous) lo = -kPi, hi = kPi;
      q(i) = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    consider(q);
  }
  return loads;
}

}  // namespace armenv::model
