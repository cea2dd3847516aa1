// The inverse-dynamics regressor and the base parameters (see regressor.h).
//
// The body force of the Newton-Euler backward pass, f_i = I_i a_i + v_i x* I_i v_i, is linear in
// body i's spatial inertia, and that inertia (world frame, about the world origin, spatial.h) is
// linear in the body-frame standard parameters: for the pose (R, p) of the body frame,
//   mass       = m
//   moment h   = m p + R (m c)
//   rotational = m (|p|^2 1 - p p^T) + 2 (p . R mc) 1 - p (R mc)^T - (R mc) p^T + R I_o R^T
// So each of the ten parameters has a "unit body" whose force is the regressor's column for
// every joint k at or above body i: Y(k, 10 i + j) = S_k . f_ij.
#include "env/dynamics/regressor.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

namespace armenv::dynamics {

namespace {

const char* const kInertialNames[kInertialParams] = {"m",   "mcx", "mcy", "mcz", "Ixx",
                                                     "Ixy", "Ixz", "Iyy", "Iyz", "Izz"};
const char* const kJointNames[kJointParams] = {"damping", "coulomb", "armature"};

void CheckSize(const char* name, const VectorRef& v, int n) {
  if (v.size() != n) {
    throw std::invalid_argument(std::string(name) + ": expected " + std::to_string(n) +
                                " values, got " + std::to_string(v.size()));
  }
}

// (inertia parameters Ixx, Ixy, Ixz, Iyy, Iyz, Izz) => the symmetric tensor
Eigen::Matrix3d Tensor(const double* p) {
  Eigen::Matrix3d t;
  t << p[0], p[1], p[2], p[1], p[3], p[4], p[2], p[4], p[5];
  return t;
}

// (body rotation R, origin p, parameter j) => the world spatial inertia of parameter j = 1
SpatialInertia UnitInertia(const Eigen::Matrix3d& r, const Eigen::Vector3d& p, int j) {
  SpatialInertia s;
  if (j == 0) {
    s.mass = 1;
    s.moment = p;
    s.rotational = p.squaredNorm() * Eigen::Matrix3d::Identity() - p * p.transpose();
  } else if (j <= 3) {
    const Eigen::Vector3d h = r.col(j - 1);
    s.moment = h;
    s.rotational =
        2 * p.dot(h) * Eigen::Matrix3d::Identity() - p * h.transpose() - h * p.transpose();
  } else {
    double unit[6] = {0, 0, 0, 0, 0, 0};
    unit[j - 4] = 1;
    s.rotational = r * Tensor(unit) * r.transpose();
  }
  return s;
}

// (x) => its sign, 0 at 0
double Sign(double x) { return x > 0 ? 1.0 : x < 0 ? -1.0 : 0.0; }

// (value) => shortest decimal of 6 significant digits
std::string Short(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.6g", v);
  return text;
}

}  // namespace

std::vector<std::string> StandardParameterNames(const Model& model) {
  std::vector<std::string> names;
  for (const Body& b : model.bodies) {
    for (const char* n : kInertialNames) names.push_back(b.link_name + "." + n);
  }
  for (const Body& b : model.bodies) {
    for (const char* n : kJointNames) names.push_back(b.joint_name + "." + n);
  }
  return names;
}

Eigen::VectorXd StandardParameters(const Model& model, const Eigen::VectorXd& armature) {
  const int nv = model.nv();
  if (armature.size() != 0 && armature.size() != nv) {
    throw std::invalid_argument("armature: expected " + std::to_string(nv) + " values, got " +
                                std::to_string(armature.size()));
  }
  Eigen::VectorXd pi = Eigen::VectorXd::Zero(StandardParameterCount(model));
  for (int i = 0; i < nv; ++i) {
    const Body& b = model.bodies[i];
    const Eigen::Vector3d& c = b.com;
    const Eigen::Matrix3d io =
        b.inertia + b.mass * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
    PackInertialParameters(b.mass, b.mass * c, io, pi.data() + InertialColumn(i, 0));
    pi[JointColumn(model, i, 0)] = b.damping;
    pi[JointColumn(model, i, 1)] = b.friction;
    pi[JointColumn(model, i, 2)] = armature.size() ? armature[i] : 0.0;
  }
  return pi;
}

Model ModelWithParameters(const Model& model, const Eigen::VectorXd& pi,
                          Eigen::VectorXd* armature) {
  CheckSize("pi", pi, StandardParameterCount(model));
  Model out = model;
  if (armature) armature->resize(model.nv());
  for (int i = 0; i < model.nv(); ++i) {
    Body& b = out.bodies[i];
    const double* p = pi.data() + InertialColumn(i, 0);
    if (!(p[0] > 0)) {
      throw std::invalid_argument(b.link_name + ": mass must be > 0, got " + Short(p[0]));
    }
    b.mass = p[0];
    b.com = Eigen::Vector3d(p[1], p[2], p[3]) / p[0];
    const Eigen::Vector3d& c = b.com;
    b.inertia = Tensor(p + 4) -
                b.mass * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
    b.damping = pi[JointColumn(model, i, 0)];
    b.friction = pi[JointColumn(model, i, 1)];
    if (armature) (*armature)[i] = pi[JointColumn(model, i, 2)];
  }
  return out;
}

void ComputeRegressor(const Model& model, Data& data, const VectorRef& q, const VectorRef& qd,
                      const VectorRef& qdd, Eigen::Ref<Eigen::MatrixXd> Y) {
  const int nv = model.nv();
  CheckSize("qd", qd, nv);
  CheckSize("qdd", qdd, nv);
  if (Y.rows() != nv || Y.cols() != StandardParameterCount(model)) {
    throw std::invalid_argument("regressor: expected " + std::to_string(nv) + " x " +
                                std::to_string(StandardParameterCount(model)) + ", got " +
                                std::to_string(Y.rows()) + " x " + std::to_string(Y.cols()));
  }
  ForwardKinematics(model, data, q);
  Y.setZero();
  // forward pass: body velocities and accelerations (gravity as a base acceleration)
  for (int i = 0; i < nv; ++i) {
    const int p = model.bodies[i].parent;
    const Vector6d vj = data.axis[i] * qd[i];
    if (p >= 0) {
      data.velocity[i] = data.velocity[p] + vj;
      data.acceleration[i] = data.acceleration[p];
    } else {
      data.velocity[i] = vj;
      data.acceleration[i].setZero();
      data.acceleration[i].tail<3>() = -model.gravity;
    }
    data.acceleration[i] += CrossMotion(data.velocity[i], vj) + data.axis[i] * qdd[i];
  }
  // each body's ten unit forces, projected on the axes of its joint and the joints above it
  for (int i = 0; i < nv; ++i) {
    const Vector6d& v = data.velocity[i];
    const Vector6d& a = data.acceleration[i];
    for (int j = 0; j < kInertialParams; ++j) {
      const SpatialInertia unit = UnitInertia(data.rotation[i], data.position[i], j);
      const Vector6d f = unit * a + CrossForce(v, unit * v);
      for (int k = i; k >= 0; k = model.bodies[k].parent) {
        Y(k, InertialColumn(i, j)) = data.axis[k].dot(f);
      }
    }
    // the joint's own terms
    Y(i, JointColumn(model, i, 0)) = qd[i];
    Y(i, JointColumn(model, i, 1)) = Sign(qd[i]);
    Y(i, JointColumn(model, i, 2)) = qdd[i];
  }
}

BaseParameters ComputeBaseParameters(const Model& model, int states, unsigned seed) {
  const int nv = model.nv(), np = StandardParameterCount(model);
  if (states < 1) throw std::invalid_argument("base parameters: states must be >= 1");
  // stacked regressor over random states
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1), rate(-2, 2), accel(-5, 5);
  Data data(model);
  Eigen::MatrixXd stacked(static_cast<Eigen::Index>(states) * nv, np);
  Eigen::VectorXd q(nv), qd(nv), qdd(nv);
  for (int s = 0; s < states; ++s) {
    for (int i = 0; i < nv; ++i) {
      const Body& b = model.bodies[i];
      const double lo = b.limited ? b.lower : -M_PI, hi = b.limited ? b.upper : M_PI;
      q[i] = lo + (hi - lo) * unit(rng);
      qd[i] = rate(rng);
      qdd[i] = accel(rng);
    }
    ComputeRegressor(model, data, q, qd, qdd, stacked.middleRows(s * nv, nv));
  }
  // unit-norm columns, so that units do not decide the pivots; zero columns move no joint
  BaseParameters base;
  base.unidentifiable.assign(np, false);
  Eigen::VectorXd norms = stacked.colwise().norm().transpose();
  const double largest = norms.maxCoeff();
  for (int c = 0; c < np; ++c) {
    if (norms[c] <= kBaseRankTolerance * largest) {
      base.unidentifiable[c] = true;
      norms[c] = 1;
      stacked.col(c).setZero();
    } else {
      stacked.col(c) /= norms[c];
    }
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(stacked);
  const Eigen::MatrixXd r_full = qr.matrixR()
                                     .topRows(std::min<Eigen::Index>(np, stacked.rows()))
                                     .triangularView<Eigen::Upper>();
  const double r00 = std::abs(r_full(0, 0));
  int rank = 0;
  while (rank < r_full.rows() && rank < np &&
         std::abs(r_full(rank, rank)) > kBaseRankTolerance * r00) {
    ++rank;
  }
  base.rank = rank;
  const auto& perm = qr.colsPermutation().indices();
  for (int j = 0; j < np; ++j) (j < rank ? base.independent : base.dependent).push_back(perm[j]);
  // Y_d = Y_b K: K_scaled = R11^-1 R12, unscaled by the column norms
  const Eigen::MatrixXd r11 = r_full.topLeftCorner(rank, rank);
  const Eigen::MatrixXd r12 = r_full.topRightCorner(rank, np - rank);
  Eigen::MatrixXd k_scaled = r11.triangularView<Eigen::Upper>().solve(r12);
  base.K.resize(rank, np - rank);
  for (int a = 0; a < rank; ++a) {
    for (int d = 0; d < np - rank; ++d) {
      const double v = k_scaled(a, d) * norms[base.dependent[d]] / norms[base.independent[a]];
      base.K(a, d) = base.unidentifiable[base.dependent[d]] ? 0.0 : v;
    }
  }
  base.map = Eigen::MatrixXd::Zero(rank, np);
  const std::vector<std::string> names = StandardParameterNames(model);
  for (int a = 0; a < rank; ++a) {
    base.map(a, base.independent[a]) = 1;
    std::string name = names[base.independent[a]];
    for (int d = 0; d < np - rank; ++d) {
      const double k = base.K(a, d);
      base.map(a, base.dependent[d]) = k;
      // coefficients below the rank tolerance are round-off of exact zeros
      if (std::abs(k) <= 1e-9 * (1 + std::abs(k))) {
        base.map(a, base.dependent[d]) = 0;
        base.K(a, d) = 0;
        continue;
      }
      name += (k < 0 ? " - " : " + ");
      if (std::abs(std::abs(k) - 1) > 1e-9) name += Short(std::abs(k)) + " ";
      name += names[base.dependent[d]];
    }
    base.names.push_back(name);
  }
  return base;
}

Eigen::MatrixXd BaseRegressor(const BaseParameters& base, const Eigen::MatrixXd& Y) {
  Eigen::MatrixXd out(Y.rows(), base.rank);
  for (int a = 0; a < base.rank; ++a) out.col(a) = Y.col(base.independent[a]);
  return out;
}

}  // namespace armenv::dynamics
