// The inverse-dynamics regressor: tau = Y(q, qd, qdd) pi, linear in the standard parameters pi,
// and its reduction to the identifiable base parameters (what system identification fits).
//
// Standard parameters (13 nv), in this order:
//   body i, columns 10 i .. 10 i + 9, in the body (joint) frame, i.e. the URDF link frame:
//     m, m cx, m cy, m cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz
//     (kg, kg m, kg m^2), the inertia taken about the joint frame ORIGIN (not the com):
//     I_o = I_com + m (|c|^2 1 - c c^T)
//   joint k, columns 10 nv + 3 k .. 10 nv + 3 k + 2: the joint's own terms
//     viscous damping d (N m s/rad), Coulomb friction f (N m), armature a (kg m^2)
//     tau_k += d qd_k + f sign(qd_k) + a qdd_k    (sign(0) = 0)
// (N s/m, N, kg for prismatic joints.) With zero friction terms Y pi equals Rnea's tau; the
// joint terms are what MuJoCo adds: dof_damping, dof_frictionloss (a soft Coulomb) and
// dof_armature.
//
// Base parameters: Y stacked over random states has rank r < 13 nv (some parameters never move
// a joint, others only in fixed combinations). BaseParameters finds r and a set of r
// independent columns by QR with column pivoting of the stacked regressor; every other column is
// a fixed combination of them, so tau = Y_b beta with Y_b the r chosen columns and
// beta = pi_b + K pi_d (K = R11^-1 R12 from the QR). beta is what data can determine.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "env/dynamics/dynamics.h"
#include "env/dynamics/model.h"

namespace armenv::dynamics {

inline constexpr int kInertialParams = 10;  // per body
inline constexpr int kJointParams = 3;      // per joint: damping, Coulomb, armature

// (model) => 13 nv, the number of standard parameters
inline int StandardParameterCount(const Model& model) {
  return (kInertialParams + kJointParams) * model.nv();
}
// (body, k in 0..9) => column of its k-th inertial parameter
inline int InertialColumn(int body, int k) { return kInertialParams * body + k; }
// (mass kg, first moment m c (3) kg m, inertia about the joint frame origin kg m^2) => the ten
// standard parameters in column order: m, m cx, m cy, m cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz
inline void PackInertialParameters(double mass, const Eigen::Vector3d& first_moment,
                                   const Eigen::Matrix3d& inertia_origin, double* p) {
  p[0] = mass;
  p[1] = first_moment.x();
  p[2] = first_moment.y();
  p[3] = first_moment.z();
  p[4] = inertia_origin(0, 0);
  p[5] = inertia_origin(0, 1);
  p[6] = inertia_origin(0, 2);
  p[7] = inertia_origin(1, 1);
  p[8] = inertia_origin(1, 2);
  p[9] = inertia_origin(2, 2);
}
// (model, joint, k in 0..2: damping, Coulomb, armature) => column of the joint term
inline int JointColumn(const Model& model, int joint, int k) {
  return kInertialParams * model.nv() + kJointParams * joint + k;
}

// (model) => the standard parameters' names (13 nv): "LINK.m", "LINK.mcx", ... "LINK.Izz",
// "JOINT.damping", "JOINT.coulomb", "JOINT.armature"
std::vector<std::string> StandardParameterNames(const Model& model);

// (model, armature (nv) or empty = 0) => pi (13 nv): the bodies' mass, first moment and inertia
// about the joint frame origin, the joints' damping and friction (Body::friction as Coulomb)
Eigen::VectorXd StandardParameters(const Model& model, const Eigen::VectorXd& armature = {});

// (model, pi (13 nv)) => a copy of the model with the bodies' mass, com and central inertia and
// the joints' damping and friction taken from pi; armature (nv) written to *armature if given.
// Throws std::invalid_argument when a mass is not > 0 (the com is then undefined).
Model ModelWithParameters(const Model& model, const Eigen::VectorXd& pi,
                          Eigen::VectorXd* armature = nullptr);

// (model, q, qd, qdd) => Y (nv x 13 nv) with tau = Y pi; uses data's kinematics fields as
// scratch. Throws std::invalid_argument on wrong sizes.
void ComputeRegressor(const Model& model, Data& data, const VectorRef& q, const VectorRef& qd,
                      const VectorRef& qdd, Eigen::Ref<Eigen::MatrixXd> Y);

// relative tolerance of the rank decision: |R_jj| <= kBaseRankTolerance |R_00| is zero
inline constexpr double kBaseRankTolerance = 1e-9;

struct BaseParameters {
  int rank = 0;                      // r
  std::vector<int> independent;      // (r) standard columns kept, in pivot order
  std::vector<int> dependent;        // (13 nv - r) the others
  Eigen::MatrixXd K;                 // (r x 13 nv - r) Y_d = Y_b K on every state
  Eigen::MatrixXd map;               // (r x 13 nv) beta = map pi: [1 K] in standard order
  std::vector<std::string> names;    // (r) each base parameter as its combination, readable
  std::vector<bool> unidentifiable;  // (13 nv) column identically zero (moves no joint)
};

// (model, number of random states, seed) => the base parameters from QR with column pivoting of
// Y stacked over the states (q uniform in the joint range or [-pi, pi], qd in [-2, 2] rad/s,
// qdd in [-5, 5] rad/s^2, columns scaled to unit norm before pivoting, kBaseRankTolerance)
BaseParameters ComputeBaseParameters(const Model& model, int states = 200, unsigned seed = 1);

// (base, Y (n x 13 nv)) => Y_b (n x r), the independent columns
Eigen::MatrixXd BaseRegressor(const BaseParameters& base, const Eigen::MatrixXd& Y);

}  // namespace armenv::dynamics
