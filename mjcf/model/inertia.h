// Mass, centre of mass and inertia tensor of rigid bodies (the paper's sections 3.1-3.4):
// closed forms for uniform primitives (cylinder Eq. 16-18, box, sphere), numerical integration
// for a general density rho(x) (Eq. 7-15), the parallel-axis shift, rotation of tensors, sums of
// bodies and validity checks. Eigen only. Units: kg, m, kg·m².
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <string>

namespace armenv::model {

// mass properties of one body: everything expressed in one frame F.
// `inertia` is about the centre of mass, axes parallel to F (the URDF <inertial> convention).
struct MassProperties {
  double mass = 0;                                    // kg
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // centre of mass in F, m (3)
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the com, kg·m² (3 x 3)
};

// the three primitive shapes, each centred on its own frame's origin
enum class Axis { kX = 0, kY = 1, kZ = 2 };

// (radius, height, axis, density) => uniform cylinder centred on the origin, its axis along
// `axis`: mass ρπr²h, axial moment ½Mr², transverse moments M(3r²+h²)/12 (Eq. 16-18).
MassProperties UniformCylinder(double radius, double height, Axis axis, double density);

// (size (3), density) => uniform box centred on the origin: Ixx = M(y²+z²)/12 etc.
MassProperties UniformBox(const Eigen::Vector3d& size, double density);

// (radius, density) => uniform solid sphere centred on the origin: I = 2/5·M·r².
MassProperties UniformSphere(double radius, double density);

// (inertia about com, mass, offset p from the com to point O) => inertia about O:
// I_O = I_com + m (|p|² 1 − p pᵀ) (parallel-axis theorem, Steiner).
Eigen::Matrix3d ShiftInertia(const Eigen::Matrix3d& inertia_com, double mass,
                             const Eigen::Vector3d& offset);

// (rotation R from frame B to frame F, inertia in B's axes) => inertia in F's axes: R I Rᵀ.
Eigen::Matrix3d RotateInertia(const Eigen::Matrix3d& rotation, const Eigen::Matrix3d& inertia);

// (pose of the body frame B in F, properties in B) => the same properties expressed in F.
MassProperties Transform(const Eigen::Isometry3d& pose, const MassProperties& body);

// (a, b in the same frame) => the composite body (masses add, com is the weighted mean,
// inertias are shifted to the composite com and added).
MassProperties Combine(const MassProperties& a, const MassProperties& b);

// (properties) => inertia about the frame origin (what the paper's Table 5 lists for links 2-5).
Eigen::Matrix3d InertiaAboutOrigin(const MassProperties& body);

// (properties) => "" when valid, else what is wrong: mass must be finite and > 0, the tensor
// finite, symmetric (relative 1e-9), positive definite, and its principal moments must satisfy
// the triangle inequality A + B >= C (relative tolerance 1e-9).
std::string CheckMassProperties(const MassProperties& body);

// a general density ρ(x), kg/m³, x in the shape's frame (m)
using DensityFn = std::function<double(const Eigen::Vector3d&)>;

// the region a general density is integrated over, centred on the origin like the primitives
struct Region {
  enum class Kind { kBox, kCylinder, kSphere } kind = Kind::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box edges, m (3)
  double radius = 0;                               // cylinder/sphere, m
  double height = 0;                               // cylinder, m
  Axis axis = Axis::kZ;                            // cylinder axis
};

// (region, ρ(x), points per dimension) => mass, com and inertia about the com by Gauss-Legendre
// quadrature of Eq. 7, 8 and 10-15 in the region's natural coordinates (cartesian for the box,
// cylindrical for the cylinder, spherical for the sphere). Exact for a uniform density and for
// low-degree polynomial densities; `points` is clamped to [2, 64]. Throws std::invalid_argument
// for a non-positive dimension or a non-finite or negative density value.
MassProperties IntegrateMassProperties(const Region& region, const DensityFn& density,
                                       int points = 16);

}  // namespace armenv::model
