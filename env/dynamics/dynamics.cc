// Lagrange-Euler, Newton-Euler and direct dynamics on a kinematic tree (see dynamics.h).
// Everything runs in the world frame about the world origin, so every body's motion axis S_i,
// spatial inertia and velocity live in one frame and no per-joint transform is needed in the
// recursions. No function here allocates: all storage is in Data.
#include "env/dynamics/dynamics.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace armenv::dynamics {

namespace {

// (name, vector, expected size) => throws std::invalid_argument on a size mismatch
void CheckSize(const char* name, const VectorRef& v, int n) {
  if (v.size() != n) {
    throw std::invalid_argument(std::string(name) + ": expected " + std::to_string(n) +
                                " values, got " + std::to_string(v.size()));
  }
}

// (rotation) => true when it is exactly the identity (a URDF joint origin without rpy)
bool IsIdentity(const Eigen::Matrix3d& r) {
  return r(0, 0) == 1 && r(1, 1) == 1 && r(2, 2) == 1 && r(0, 1) == 0 && r(0, 2) == 0 &&
         r(1, 0) == 0 && r(1, 2) == 0 && r(2, 0) == 0 && r(2, 1) == 0;
}

// (unit axis, angle, rotation R) => R = R * Rot(axis, angle). An axis along +-x, +-y or +-z (as
// nearly every URDF joint has) mixes two columns of R; any other axis goes through Rodrigues.
void RotateAboutAxis(const Eigen::Vector3d& axis, double angle, Eigen::Matrix3d& r) {
  int k = -1;
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    if ((axis[a] == 1 || axis[a] == -1) && axis[b] == 0 && axis[c] == 0) k = a;
  }
  if (k < 0) {
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    const Eigen::Matrix3d before = r;
    r.noalias() = before * turn;
    return;
  }
  const double theta = axis[k] * angle;
  const double c = std::cos(theta), s = std::sin(theta);
  // about axis k, the columns a, b (a = k+1, b = k+2 mod 3) turn in their plane
  const int a = (k + 1) % 3, b = (k + 2) % 3;
  const Eigen::Vector3d ca = r.col(a), cb = r.col(b);
  r.col(a) = c * ca + s * cb;
  r.col(b) = c * cb - s * ca;
}

// (model, q) => poses, motion axes and world inertias: what every dynamics function needs
void Kinematics(const Model& model, Data& data, const VectorRef& q) {
  ForwardKinematics(model, data, q);
  ComputeBodyInertias(model, data);
}

// (axis S, body point c) => velocity of the point per unit joint rate (a column of Jv)
Eigen::Vector3d PointVelocity(const Vector6d& s, const Eigen::Vector3d& c) {
  return s.tail<3>() + s.head<3>().cross(c);
}

// (model, data with kinematics, qd) => data.velocity
void VelocityPass(const Model& model, Data& data, const VectorRef& qd) {
  for (int i = 0; i < data.nv; ++i) {
    const int p = model.bodies[i].parent;
    data.velocity[i] = data.axis[i] * qd[i];
    if (p >= 0) data.velocity[i] += data.velocity[p];
  }
}

// (model, data with kinematics, qd, qdd or null, gravity on/off, wrenches or null) => out:
// recursive Newton-Euler, forward pass for motion, backward pass for forces
void RneaPass(const Model& model, Data& data, const VectorRef& qd, const VectorRef* qdd,
              bool gravity, const Eigen::MatrixXd* external, Eigen::VectorXd& out) {
  const int nv = data.nv;
  Vector6d base_acceleration = Vector6d::Zero();
  if (gravity) base_acceleration.tail<3>() = -model.gravity;  // gravity as a base acceleration
  // forward: velocities and accelerations
  for (int i = 0; i < nv; ++i) {
    const int p = model.bodies[i].parent;
    const Vector6d& s = data.axis[i];
    const Vector6d vj = s * qd[i];
    if (p >= 0) {
      data.velocity[i] = data.velocity[p] + vj;
      data.acceleration[i] = data.acceleration[p];
    } else {
      data.velocity[i] = vj;
      data.acceleration[i] = base_acceleration;
    }
    data.acceleration[i] += CrossMotion(data.velocity[i], vj);
    if (qdd) data.acceleration[i] += s * (*qdd)[i];
    // net force: f = I a + v x* I v (minus what is applied from outside)
    const SpatialInertia& inertia = data.inertia[i];
    data.force[i] =
        inertia * data.acceleration[i] + CrossForce(data.velocity[i], inertia * data.velocity[i]);
    if (external) {
      const Eigen::Vector3d f = external->col(i).head<3>();
      const Eigen::Vector3d n = external->col(i).tail<3>();
      data.force[i].head<3>() -= n + data.com[i].cross(f);
      data.force[i].tail<3>() -= f;
    }
  }
  // backward: joint torques, forces passed to parents
  for (int i = nv - 1; i >= 0; --i) {
    out[i] = data.axis[i].dot(data.force[i]);
    const int p = model.bodies[i].parent;
    if (p >= 0) data.force[p] += data.force[i];
  }
}

// (model, data with kinematics) => data.composite, data.composite_axis, data.M (CRBA)
void CompositePass(const Model& model, Data& data) {
  const int nv = data.nv;
  for (int i = 0; i < nv; ++i) data.composite[i] = data.inertia[i];
  for (int i = nv - 1; i >= 0; --i) {
    const int p = model.bodies[i].parent;
    if (p >= 0) data.composite[p] += data.composite[i];
  }
  data.M.setZero();
  for (int j = 0; j < nv; ++j) {
    const Vector6d f = data.composite[j] * data.axis[j];
    data.composite_axis[j] = f;
    for (int k = j; k >= 0; k = model.bodies[k].parent) {
      data.M(k, j) = data.axis[k].dot(f);
      data.M(j, k) = data.M(k, j);
    }
  }
}

}  // namespace

Data::Data(const Model& model)
    : nv(model.nv()),
      rotation(nv),
      position(nv),
      axis(nv),
      com(nv),
      inertia_com(nv),
      inertia(nv),
      velocity(nv),
      acceleration(nv),
      force(nv),
      composite(nv),
      composite_axis(nv),
      M(Eigen::MatrixXd::Zero(nv, nv)),
      C(Eigen::MatrixXd::Zero(nv, nv)),
      dM(nv, Eigen::MatrixXd::Zero(nv, nv)),
      dM_dt(Eigen::MatrixXd::Zero(nv, nv)),
      dM_qd(Eigen::MatrixXd::Zero(nv, nv)),
      g(Eigen::VectorXd::Zero(nv)),
      bias(Eigen::VectorXd::Zero(nv)),
      tau(Eigen::VectorXd::Zero(nv)),
      qdd(Eigen::VectorXd::Zero(nv)),
      jacobian(Eigen::MatrixXd::Zero(6, nv)),
      llt(nv),
      rk_q(Eigen::VectorXd::Zero(nv)),
      linear_columns(nv) {
  for (auto& v : rk_v) v = Eigen::VectorXd::Zero(nv);
  for (auto& a : rk_a) a = Eigen::VectorXd::Zero(nv);
  // factor an identity once so the LLT's storage has its final size
  llt.compute(Eigen::MatrixXd::Identity(nv, nv));
}

void ForwardKinematics(const Model& model, Data& data, const VectorRef& q) {
  CheckSize("q", q, data.nv);
  for (int i = 0; i < data.nv; ++i) {
    const Body& b = model.bodies[i];
    Eigen::Matrix3d& r = data.rotation[i];
    Eigen::Vector3d& p = data.position[i];
    // joint frame in the world: parent pose composed with the fixed tree transform
    if (b.parent >= 0) {
      const Eigen::Matrix3d& rp = data.rotation[b.parent];
      if (IsIdentity(b.tree_rotation)) {
        r = rp;
      } else {
        r.noalias() = rp * b.tree_rotation;
      }
      p.noalias() = rp * b.tree_translation;
      p += data.position[b.parent];
    } else {
      r = b.tree_rotation;
      p = b.tree_translation;
    }
    // then the joint's own motion along or about its axis (in the joint frame)
    if (b.type == JointType::kPrismatic) {
      p.noalias() += r * (b.axis * q[i]);
    } else {
      RotateAboutAxis(b.axis, q[i], r);
    }
    // motion axis: [z; o x z] for revolute, [0; z] for prismatic
    const Eigen::Vector3d z = r * b.axis;
    if (b.type == JointType::kPrismatic) {
      data.axis[i] << 0, 0, 0, z;
    } else {
      data.axis[i] << z, p.cross(z);
    }
  }
}

void ComputeBodyInertias(const Model& model, Data& data) {
  for (int i = 0; i < data.nv; ++i) {
    const Body& b = model.bodies[i];
    const Eigen::Matrix3d& r = data.rotation[i];
    data.com[i].noalias() = r * b.com;
    data.com[i] += data.position[i];
    const Eigen::Matrix3d ri = r * b.inertia;
    data.inertia_com[i].noalias() = ri * r.transpose();
    const Eigen::Vector3d& c = data.com[i];
    SpatialInertia& s = data.inertia[i];
    s.mass = b.mass;
    s.moment = b.mass * c;
    // parallel axis: I_o = I_c + m (|c|^2 1 - c c^T)
    s.rotational = data.inertia_com[i];
    s.rotational.diagonal().array() += b.mass * c.squaredNorm();
    s.rotational.noalias() -= s.moment * c.transpose();
  }
}

void FramePose(const Model& model, const Data& data, int frame, Eigen::Matrix3d* rotation,
               Eigen::Vector3d* position) {
  const Frame& f = model.frames.at(frame);
  if (f.body < 0) {
    *rotation = f.rotation;
    *position = f.translation;
    return;
  }
  rotation->noalias() = data.rotation[f.body] * f.rotation;
  position->noalias() = data.rotation[f.body] * f.translation;
  *position += data.position[f.body];
}

void ComputeFrameJacobian(const Model& model, Data& data, int frame) {
  const Frame& f = model.frames.at(frame);
  data.jacobian.setZero();
  if (f.body < 0) return;
  Eigen::Vector3d point = data.rotation[f.body] * f.translation;
  point += data.position[f.body];
  for (int k = f.body; k >= 0; k = model.bodies[k].parent) {
    data.jacobian.col(k).head<3>() = PointVelocity(data.axis[k], point);
    data.jacobian.col(k).tail<3>() = data.axis[k].head<3>();
  }
}

void ComputeMassMatrix(const Model& model, Data& data, const VectorRef& q) {
  Kinematics(model, data, q);
  CompositePass(model, data);
}

void ComputeMassMatrixFromJacobians(const Model& model, Data& data, const VectorRef& q) {
  Kinematics(model, data, q);
  data.M.setZero();
  // for each link: the columns of its com Jacobian, then the two quadratic forms of Eq. 23
  for (int b = 0; b < data.nv; ++b) {
    const double m = model.bodies[b].mass;
    const Eigen::Matrix3d& inertia = data.inertia_com[b];
    for (int k = b; k >= 0; k = model.bodies[k].parent) {
      data.linear_columns[k] = PointVelocity(data.axis[k], data.com[b]);
    }
    for (int j = b; j >= 0; j = model.bodies[j].parent) {
      const Eigen::Vector3d wj = data.axis[j].head<3>();
      const Eigen::Vector3d iw = inertia * wj;
      for (int k = j; k >= 0; k = model.bodies[k].parent) {
        const double value =
            m * data.linear_columns[k].dot(data.linear_columns[j]) + data.axis[k].head<3>().dot(iw);
        data.M(k, j) += value;
        if (k != j) data.M(j, k) += value;
      }
    }
  }
}

void ComputeCoriolisMatrix(const Model& model, Data& data, const VectorRef& q,
                           const VectorRef& qd) {
  const int nv = data.nv;
  CheckSize("qd", qd, nv);
  Kinematics(model, data, q);
  CompositePass(model, data);
  // dD/dq_i for every pair k <= j (k ancestor-or-self of j), D_kj = S_k . Ic_j S_j:
  //   i <= k:           0 (moving both axes and the subtree together changes nothing)
  //   k < i <= j:       S_k . (S_i x* Ic_j S_j)
  //   j < i:            S_k . (S_i x* Ic_i S_j - Ic_i (S_i x S_j))
  //   i off the path:   0
  for (int i = 0; i < nv; ++i) data.dM[i].setZero();
  for (int j = 0; j < nv; ++j) {
    for (int k = j; k >= 0; k = model.bodies[k].parent) {
      const Vector6d& sk = data.axis[k];
      // joints between k (exclusive) and j (inclusive)
      for (int i = j; i != k; i = model.bodies[i].parent) {
        const double value = sk.dot(CrossForce(data.axis[i], data.composite_axis[j]));
        data.dM[i](k, j) = value;
        data.dM[i](j, k) = value;
      }
      // joints strictly below j
      for (int i = j + 1; i < nv; ++i) {
        if (!model.IsAncestorOrSelf(j, i)) continue;
        const Vector6d& si = data.axis[i];
        const SpatialInertia& ic = data.composite[i];
        const double value =
            sk.dot(CrossForce(si, ic * data.axis[j]) - ic * CrossMotion(si, data.axis[j]));
        data.dM[i](k, j) = value;
        data.dM[i](j, k) = value;
      }
    }
  }
  // C = (dD/dt + A - A^T) / 2 with A(:, j) = dD/dq_j qd
  data.dM_dt.setZero();
  for (int i = 0; i < nv; ++i) {
    data.dM_dt += qd[i] * data.dM[i];
    data.dM_qd.col(i).noalias() = data.dM[i] * qd;
  }
  data.C = 0.5 * (data.dM_dt + data.dM_qd - data.dM_qd.transpose());
}

void ComputeGravity(const Model& model, Data& data, const VectorRef& q) {
  Kinematics(model, data, q);
  // g_k = dP/dq_k = -sum over links b moved by k of m_b gravity . Jv_k(b)
  data.g.setZero();
  for (int b = 0; b < data.nv; ++b) {
    const double m = model.bodies[b].mass;
    for (int k = b; k >= 0; k = model.bodies[k].parent) {
      data.g[k] -= m * model.gravity.dot(PointVelocity(data.axis[k], data.com[b]));
    }
  }
}

double KineticEnergy(const Model& model, Data& data, const VectorRef& q, const VectorRef& qd) {
  CheckSize("qd", qd, data.nv);
  Kinematics(model, data, q);
  VelocityPass(model, data, qd);
  double energy = 0;
  for (int i = 0; i < data.nv; ++i) {
    const Eigen::Vector3d w = data.velocity[i].head<3>();
    const Eigen::Vector3d v = PointVelocity(data.velocity[i], data.com[i]);
    energy += 0.5 * (model.bodies[i].mass * v.squaredNorm() + w.dot(data.inertia_com[i] * w));
  }
  return energy;
}

double PotentialEnergy(const Model& model, Data& data, const VectorRef& q) {
  Kinematics(model, data, q);
  double energy = 0;
  for (int i = 0; i < data.nv; ++i) {
    energy -= model.bodies[i].mass * model.gravity.dot(data.com[i]);
  }
  return energy;
}

void Rnea(const Model& model, Data& data, const VectorRef& q, const VectorRef& qd,
          const VectorRef& qdd, const Eigen::MatrixXd* external) {
  CheckSize("qd", qd, data.nv);
  CheckSize("qdd", qdd, data.nv);
  if (external && (external->rows() != 6 || external->cols() != data.nv)) {
    throw std::invalid_argument("external wrenches: expected 6 x " + std::to_string(data.nv) +
                                ", got " + std::to_string(external->rows()) + " x " +
                                std::to_string(external->cols()));
  }
  Kinematics(model, data, q);
  RneaPass(model, data, qd, &qdd, true, external, data.tau);
}

void InverseDynamicsLagrange(const Model& model, Data& data, const VectorRef& q,
                             const VectorRef& qd, const VectorRef& qdd) {
  CheckSize("qdd", qdd, data.nv);
  ComputeCoriolisMatrix(model, data, q, qd);
  ComputeGravity(model, data, q);
  ComputeMassMatrixFromJacobians(model, data, q);
  data.tau.noalias() = data.M * qdd;
  data.tau.noalias() += data.C * qd;
  data.tau += data.g;
}

bool ForwardDynamics(const Model& model, Data& data, const VectorRef& q, const VectorRef& qd,
                     const VectorRef& tau) {
  CheckSize("qd", qd, data.nv);
  CheckSize("tau", tau, data.nv);
  Kinematics(model, data, q);
  CompositePass(model, data);
  RneaPass(model, data, qd, nullptr, true, nullptr, data.bias);
  // qdd = D^-1 (tau - bias - damping qd)
  for (int i = 0; i < data.nv; ++i) {
    data.qdd[i] = tau[i] - data.bias[i] - model.bodies[i].damping * qd[i];
  }
  data.llt.compute(data.M);
  if (data.llt.info() != Eigen::Success) {
    data.qdd.setConstant(std::numeric_limits<double>::quiet_NaN());
    return false;
  }
  data.llt.solveInPlace(data.qdd);
  return true;
}

bool StepSemiImplicitEuler(const Model& model, Data& data, Eigen::Ref<Eigen::VectorXd> q,
                           Eigen::Ref<Eigen::VectorXd> qd, const VectorRef& tau, double h) {
  const bool ok = ForwardDynamics(model, data, q, qd, tau);
  qd += h * data.qdd;
  q += h * qd;
  return ok;
}

bool StepRk4(const Model& model, Data& data, Eigen::Ref<Eigen::VectorXd> q,
             Eigen::Ref<Eigen::VectorXd> qd, const VectorRef& tau, double h) {
  // stages: (q, qd) -> a1; (q + h/2 qd, qd + h/2 a1) -> a2; ... ; classical weights 1 2 2 1
  bool ok = ForwardDynamics(model, data, q, qd, tau);
  data.rk_a[0] = data.qdd;
  data.rk_q = q + 0.5 * h * qd;
  data.rk_v[0] = qd + 0.5 * h * data.rk_a[0];
  ok &= ForwardDynamics(model, data, data.rk_q, data.rk_v[0], tau);
  data.rk_a[1] = data.qdd;
  data.rk_q = q + 0.5 * h * data.rk_v[0];
  data.rk_v[1] = qd + 0.5 * h * data.rk_a[1];
  ok &= ForwardDynamics(model, data, data.rk_q, data.rk_v[1], tau);
  data.rk_a[2] = data.qdd;
  data.rk_q = q + h * data.rk_v[1];
  data.rk_v[2] = qd + h * data.rk_a[2];
  ok &= ForwardDynamics(model, data, data.rk_q, data.rk_v[2], tau);
  data.rk_a[3] = data.qdd;
  q += (h / 6) * (qd + 2 * data.rk_v[0] + 2 * data.rk_v[1] + data.rk_v[2]);
  qd += (h / 6) * (data.rk_a[0] + 2 * data.rk_a[1] + 2 * data.rk_a[2] + data.rk_a[3]);
  return ok;
}

}  // namespace armenv::dynamics
