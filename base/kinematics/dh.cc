#include "base/kinematics/dh.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace armenv::kinematics {

namespace {

void CheckSize(const DhChain& chain, const Eigen::VectorXd& q) {
  if (q.size() != chain.size()) {
    throw std::invalid_argument("joint vector has the wrong size: expected " +
                                std::to_string(chain.size()) + ", got " + std::to_string(q.size()));
  }
}

void CheckLink(const DhChain& chain, int link) {
  if (link < 0 || link > chain.size()) {
    throw std::invalid_argument("link index out of range: expected 0.." +
                                std::to_string(chain.size()) + ", got " + std::to_string(link));
  }
}

}  // namespace

Eigen::Isometry3d DhTransform(double a, double alpha, double d, double theta) {
  // closed form of Rz(θ) Tz(d) Tx(a) Rx(α)
  const double ct = std::cos(theta), st = std::sin(theta);
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  Eigen::Isometry3d h = Eigen::Isometry3d::Identity();
  h.linear() << ct, -st * ca, st * sa,  //
      st, ct * ca, -ct * sa,            //
      0, sa, ca;
  h.translation() << a * ct, a * st, d;
  return h;
}

Eigen::Isometry3d JointTransform(const DhJoint& joint, double q) {
  if (joint.prismatic) return DhTransform(joint.a, joint.alpha, joint.d + q, joint.theta_offset);
  return DhTransform(joint.a, joint.alpha, joint.d, joint.theta_offset + q);
}

std::vector<Eigen::Isometry3d> LinkFrames(const DhChain& chain, const Eigen::VectorXd& q) {
  CheckSize(chain, q);
  std::vector<Eigen::Isometry3d> frames(chain.size() + 1, Eigen::Isometry3d::Identity());
  for (int i = 0; i < chain.size(); ++i) {
    frames[i + 1] = frames[i] * JointTransform(chain.joints[i], q(i));
  }
  return frames;
}

Eigen::Isometry3d EndFrame(const DhChain& chain, const Eigen::VectorXd& q) {
  return LinkFrames(chain, q).back();
}

Eigen::Vector3d PointInBase(const DhChain& chain, const Eigen::VectorXd& q, int link,
                            const Eigen::Vector3d& point) {
  CheckLink(chain, link);
  return LinkFrames(chain, q)[link] * point;
}

Eigen::MatrixXd GeometricJacobian(const DhChain& chain, const Eigen::VectorXd& q, int link,
                                  const Eigen::Vector3d& point) {
  CheckLink(chain, link);
  const std::vector<Eigen::Isometry3d> frames = LinkFrames(chain, q);
  const Eigen::Vector3d p = frames[link] * point;
  Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(6, chain.size());
  // joint i (0-based) moves about/along z of frame i, through frame i's origin
  for (int i = 0; i < link; ++i) {
    const Eigen::Vector3d z = frames[i].linear().col(2);
    const Eigen::Vector3d o = frames[i].translation();
    if (chain.joints[i].prismatic) {
      jac.block<3, 1>(0, i) = z;
    } else {
      jac.block<3, 1>(0, i) = z.cross(p - o);
      jac.block<3, 1>(3, i) = z;
    }
  }
  return jac;
}

}  // namespace armenv::kinematics
