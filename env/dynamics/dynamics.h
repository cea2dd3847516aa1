// Rigid-body dynamics of a kinematic tree (Eigen only, no MuJoCo): the paper's sections 3.5-3.7.
//
//   Lagrange-Euler   D(q) qdd + C(q, qd) qd + g(q) = tau                       (Eq. 27)
//     D from the link Jacobians (Eq. 23-24), C from the Christoffel symbols (Eq. 28), g from the
//     potential energy (Eq. 25-26), kinetic energy (Eq. 21).
//   Newton-Euler     tau = RNEA(q, qd, qdd), recursive, with gravity and external wrenches
//                    (Eq. 29-32); D(q) by the composite-rigid-body algorithm (fast path).
//   Direct dynamics  qdd = D^-1 (tau - C qd - g - damping qd)                 (Eq. 33-35)
//                    with semi-implicit Euler and RK4 integrators.
//
// Every function takes the constant Model and a Data made for it, and writes its results into
// the Data (fields named below). None of them allocates: Data preallocates everything. Vectors
// q, qd, qdd, tau are (nv) in the model's joint order, rad / rad/s / rad/s^2 / N m (m, m/s,
// m/s^2, N for prismatic joints). A wrong size throws std::invalid_argument "expected N, got M".
// Spatial vectors are [angular; linear] in the world frame about the world origin (spatial.h).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

#include "env/dynamics/model.h"
#include "env/dynamics/spatial.h"

namespace armenv::dynamics {

using VectorRef = Eigen::Ref<const Eigen::VectorXd>;

struct Data {
  explicit Data(const Model& model);

  int nv = 0;
  // kinematics (nv), world frame: written by ForwardKinematics and by every function below
  std::vector<Eigen::Matrix3d> rotation;  // body axes
  std::vector<Eigen::Vector3d> position;  // body (joint frame) origin, m
  std::vector<Vector6d> axis;             // joint motion subspace S_i
  // world inertias (nv): written by ComputeBodyInertias and by every dynamics function below
  std::vector<Eigen::Vector3d> com;          // centre of mass, m
  std::vector<Eigen::Matrix3d> inertia_com;  // central inertia, world axes, kg m^2
  std::vector<SpatialInertia> inertia;       // spatial inertia about the world origin

  // recursions (nv): body velocity, acceleration, net force; subtree (composite) inertia
  std::vector<Vector6d> velocity;
  std::vector<Vector6d> acceleration;
  std::vector<Vector6d> force;
  std::vector<SpatialInertia> composite;
  std::vector<Vector6d> composite_axis;  // Ic_j S_j

  Eigen::MatrixXd M;                // mass matrix D(q) (nv x nv)
  Eigen::MatrixXd C;                // Coriolis/centrifugal matrix C(q, qd) (nv x nv)
  std::vector<Eigen::MatrixXd> dM;  // dD/dq_i (nv of nv x nv), written by ComputeCoriolisMatrix
  Eigen::MatrixXd dM_dt;            // dD/dt = sum_i qd_i dD/dq_i (nv x nv)
  Eigen::MatrixXd dM_qd;            // column j = dD/dq_j qd (nv x nv)
  Eigen::VectorXd g;                // gravity torque g(q) (nv)
  Eigen::VectorXd bias;             // C(q, qd) qd + g(q) (nv), from RNEA
  Eigen::VectorXd tau;              // inverse-dynamics torque (nv)
  Eigen::VectorXd qdd;              // direct-dynamics acceleration (nv)
  Eigen::MatrixXd jacobian;         // frame Jacobian, rows [linear; angular] (6 x nv)
  Eigen::LLT<Eigen::MatrixXd> llt;  // factor of M for direct dynamics

  // integrator workspace (nv each)
  Eigen::VectorXd rk_q, rk_v[3], rk_a[4];
  std::vector<Eigen::Vector3d> linear_columns;  // per-body Jacobian scratch (nv)
};

// (model, q) => data.{rotation, position, axis}: poses and motion axes only
void ForwardKinematics(const Model& model, Data& data, const VectorRef& q);

// (model, data after ForwardKinematics) => data.{com, inertia_com, inertia} in the world
void ComputeBodyInertias(const Model& model, Data& data);

// (model, data after ForwardKinematics, frame) => frame pose in the world
void FramePose(const Model& model, const Data& data, int frame, Eigen::Matrix3d* rotation,
               Eigen::Vector3d* position);

// (model, data after ForwardKinematics, frame) => data.jacobian (6 x nv): rows 0-2 the world
// velocity of the frame origin, rows 3-5 its world angular velocity, per unit qd
void ComputeFrameJacobian(const Model& model, Data& data, int frame);

// (model, q) => data.M by the composite-rigid-body algorithm (fast path)
void ComputeMassMatrix(const Model& model, Data& data, const VectorRef& q);

// (model, q) => data.M = sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i (Eq. 23-24)
void ComputeMassMatrixFromJacobians(const Model& model, Data& data, const VectorRef& q);

// (model, q, qd) => data.C, the full Coriolis matrix from the Christoffel symbols (Eq. 28):
// C_kj = sum_i c_ijk qd_i, c_ijk = (dD_kj/dq_i + dD_ki/dq_j - dD_ij/dq_k) / 2, with dD/dq
// analytic (data.dM); also data.dM_dt, data.dM_qd. dD/dt - 2C is skew-symmetric.
void ComputeCoriolisMatrix(const Model& model, Data& data, const VectorRef& q, const VectorRef& qd);

// (model, q) => data.g = dP/dq, P = -sum_i m_i gravity^T r_i (Eq. 25-26)
void ComputeGravity(const Model& model, Data& data, const VectorRef& q);

// (model, q, qd) => kinetic energy sum_i (m_i v_i^T v_i + w_i^T I_i w_i) / 2 (Eq. 21), J
double KineticEnergy(const Model& model, Data& data, const VectorRef& q, const VectorRef& qd);

// (model, q) => potential energy -sum_i m_i gravity^T r_i (Eq. 26), J
double PotentialEnergy(const Model& model, Data& data, const VectorRef& q);

// (model, q, qd, qdd, external wrenches) => data.tau by recursive Newton-Euler (Eq. 29-32).
// `external` (6 x nv) or null: column i is the wrench applied to body i, [force; torque] in the
// world frame with the force acting at the body's centre of mass (MuJoCo's xfrc_applied
// convention); tau then balances it (tau = ID(q, qd, qdd) - J^T external).
void Rnea(const Model& model, Data& data, const VectorRef& q, const VectorRef& qd,
          const VectorRef& qdd, const Eigen::MatrixXd* external = nullptr);

// (model, q, qd, qdd) => data.tau = D qdd + C qd + g from the Lagrange-Euler terms (Eq. 27, 32);
// leaves data.M (Eq. 23), data.C and data.g set.
void InverseDynamicsLagrange(const Model& model, Data& data, const VectorRef& q,
                             const VectorRef& qd, const VectorRef& qdd);

// (model, q, qd, tau) => data.qdd = D^-1 (tau - C qd - g - damping qd) (Eq. 33), D by CRBA and
// C qd + g by RNEA (data.M, data.bias set). Returns false (qdd set to NaN) if D is not positive
// definite.
[[nodiscard]] bool ForwardDynamics(const Model& model, Data& data, const VectorRef& q,
                                   const VectorRef& qd, const VectorRef& tau);

// (model, q, qd, tau held over the step, h) => q, qd advanced by one step (Eq. 34-35):
// semi-implicit (symplectic) Euler qd += h qdd(q, qd); q += h qd. Returns ForwardDynamics' flag.
[[nodiscard]] bool StepSemiImplicitEuler(const Model& model, Data& data,
                                         Eigen::Ref<Eigen::VectorXd> q,
                                         Eigen::Ref<Eigen::VectorXd> qd, const VectorRef& tau,
                                         double h);

// (model, q, qd, tau held over the step, h) => q, qd advanced by one classical RK4 step
[[nodiscard]] bool StepRk4(const Model& model, Data& data, Eigen::Ref<Eigen::VectorXd> q,
                           Eigen::Ref<Eigen::VectorXd> qd, const VectorRef& tau, double h);

}  // namespace armenv::dynamics
