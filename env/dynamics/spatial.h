// Spatial (6-D) vector algebra used by the dynamics algorithms, all in the world frame about the
// world origin (Featherstone's notation):
//   motion  m = [w; v]  angular velocity w, velocity v of the body point at the world origin
//   force   f = [n; f]  moment n about the world origin, force f
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace armenv::dynamics {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// (motion a, motion b) => a x b, the motion cross product (rate of b moving with a)
inline Vector6d CrossMotion(const Vector6d& a, const Vector6d& b) {
  Vector6d out;
  const auto aw = a.head<3>(), av = a.tail<3>(), bw = b.head<3>(), bv = b.tail<3>();
  out.head<3>() = aw.cross(bw);
  out.tail<3>() = aw.cross(bv) + av.cross(bw);
  return out;
}

// (motion a, force f) => a x* f, the force cross product
inline Vector6d CrossForce(const Vector6d& a, const Vector6d& f) {
  Vector6d out;
  const auto aw = a.head<3>(), av = a.tail<3>(), fn = f.head<3>(), ff = f.tail<3>();
  out.head<3>() = aw.cross(fn) + av.cross(ff);
  out.tail<3>() = aw.cross(ff);
  return out;
}

// spatial inertia about the world origin, stored compactly:
//   I = [[I_o, h x], [-h x, m 1]] with h = m c (c the centre of mass)
struct SpatialInertia {
  double mass = 0;                                       // kg
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();      // h = m c, kg m
  Eigen::Matrix3d rotational = Eigen::Matrix3d::Zero();  // I_o about the origin, kg m^2

  // (motion v) => momentum I v
  Vector6d operator*(const Vector6d& v) const {
    Vector6d out;
    const auto w = v.head<3>(), lin = v.tail<3>();
    out.head<3>() = rotational * w + moment.cross(lin);
    out.tail<3>() = mass * lin - moment.cross(w);
    return out;
  }
  SpatialInertia& operator+=(const SpatialInertia& o) {
    mass += o.mass;
    moment += o.moment;
    rotational += o.rotational;
    return *this;
  }
};

}  // namespace armenv::dynamics
