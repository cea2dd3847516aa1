// Denavit-Hartenberg kinematics of a serial chain (the paper's section 2, Eq. 1-6), Eigen only:
// the standard (distal) transform H(i-1,i) = Rz(θ) Tz(d) Tx(a) Rx(α), forward kinematics of every
// link frame and of a tool point, and the geometric Jacobian, for any number of joints.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace armenv::kinematics {

// one joint's row of the DH table
struct DhJoint {
  double a = 0;             // common normal length, m
  double alpha = 0;         // twist about x_i, rad
  double d = 0;             // offset along z_(i-1), m (plus q for a prismatic joint)
  double theta_offset = 0;  // angle about z_(i-1), rad (plus q for a revolute joint)
  bool prismatic = false;   // q adds to d instead of θ
};

// a serial chain: joint i moves link i about/along z_(i-1); frame 0 is the base frame
struct DhChain {
  std::vector<DhJoint> joints;  // (n)
  int size() const { return static_cast<int>(joints.size()); }
};

// (a, α, d, θ) => H = Rz(θ) Tz(d) Tx(a) Rx(α) (Eq. 1-5)
Eigen::Isometry3d DhTransform(double a, double alpha, double d, double theta);

// (joint row, q) => H(i-1,i) at joint value q
Eigen::Isometry3d JointTransform(const DhJoint& joint, double q);

// (chain, q (n)) => H(0,i) for i = 0..n (n + 1 frames, frames[0] = identity), Eq. 6.
// Throws std::invalid_argument when q has the wrong size.
std::vector<Eigen::Isometry3d> LinkFrames(const DhChain& chain, const Eigen::VectorXd& q);

// (chain, q (n)) => H(0,n)
Eigen::Isometry3d EndFrame(const DhChain& chain, const Eigen::VectorXd& q);

// (chain, q (n), point p in frame `link`, link in 0..n) => p in the base frame
Eigen::Vector3d PointInBase(const DhChain& chain, const Eigen::VectorXd& q, int link,
                            const Eigen::Vector3d& point);

// (chain, q (n), point p fixed in frame `link`) => geometric Jacobian (6 x n) of that point:
// rows 0-2 linear velocity of p, rows 3-5 angular velocity of the link, both in the base frame,
// so [v; ω] = J q̇. Columns of joints beyond `link` are zero. Revolute column i:
// [z_(i-1) × (p − o_(i-1)); z_(i-1)]; prismatic: [z_(i-1); 0].
Eigen::MatrixXd GeometricJacobian(const DhChain& chain, const Eigen::VectorXd& q, int link,
                                  const Eigen::Vector3d& point);

}  // namespace armenv::kinematics
