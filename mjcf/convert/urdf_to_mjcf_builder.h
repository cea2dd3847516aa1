// Private to the converter's stage 2 (urdf_to_mjcf.h): the Builder that turns one parsed URDF
// into an MjcfModel, split over three files by what it builds:
//   urdf_to_mjcf.cc            checks before anything is built, the tree walk (Build), names
//   urdf_to_mjcf_bodies.cc     bodies, joints, geometry, meshes, materials, inertials
//   urdf_to_mjcf_actuators.cc  actuators, sensors, equalities, numerics, excludes, buffer sizes
// and the small geometry and mass helpers they share.
#pragma once

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <set>

#include "base/io/text_io.h"
#include "mjcf/convert/error.h"
#include "mjcf/convert/mesh_files.h"
#include "mjcf/model/inertia.h"

#include <array>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "mjcf/convert/urdf_to_mjcf.h"

namespace armenv::convert::builder {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

// an axis shorter than this is no direction
constexpr double kMinAxisNorm = 1e-12;
// preallocated contact and constraint buffers (MuJoCo 2.2 <size>): MuJoCo's own defaults as
// the floor, else this much per collision geom / per contact
constexpr int kMinContacts = 100;
constexpr int kContactsPerGeom = 10;
constexpr int kMinConstraintRows = 500;
constexpr int kRowsPerContact = 4;
// ... and at most these, whatever the model's size: MuJoCo 2.2 allocates njmax² entries
// (efc_AR, 12 bytes each), so rows growing with the geoms made the compile check of a 250-link
// star take 1.2 GB and a 1000-link one fail (--nconmax/--njmax set any size explicitly)
constexpr int kMaxAutoContacts = 500;
constexpr int kMaxAutoConstraintRows = 3000;
// eigenvalues of an inertia tensor this far below zero (relative to its trace) are rounding
constexpr double kInertiaRoundingTolerance = 1e-12;
// the deepest chain of links the converter walks (recursively: bodies, then the XML writer)
constexpr int kMaxTreeDepth = 10000;
// magnitudes beyond these belong to no robot and overflow MuJoCo's arithmetic (a mass or an
// origin of 1e308 is finite and diverges at step 0): lengths in m, masses in kg, moments in
// kg·m² (the largest mass at the largest distance)
constexpr double kMaxLength = 1e6;
constexpr double kMaxMass = 1e9;
constexpr double kMaxInertia = kMaxMass * kMaxLength * kMaxLength;

inline bool WithinLength(const urdf::Vector3& v) {
  return std::abs(v.x) <= kMaxLength && std::abs(v.y) <= kMaxLength && std::abs(v.z) <= kMaxLength;
}

inline bool Finite(double x) { return std::isfinite(x); }
inline bool Finite(const urdf::Vector3& v) { return Finite(v.x) && Finite(v.y) && Finite(v.z); }
inline bool Finite(const urdf::Pose& p) {
  return Finite(p.position) && Finite(p.rotation.x) && Finite(p.rotation.y) &&
         Finite(p.rotation.z) && Finite(p.rotation.w);
}

// (urdf pose) => the same rigid transform
inline Isometry3d ToIsometry(const urdf::Pose& p) {
  Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  q.normalize();
  Isometry3d t = Isometry3d::Identity();
  t.linear() = q.toRotationMatrix();
  t.translation() = Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

// (rotation) => unit quaternion w x y z with w >= 0; exact identity stays exact
inline Quat ToQuat(const Matrix3d& r) {
  if (r.isIdentity(0.0)) return {1, 0, 0, 0};
  Quaterniond q(r);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1;
  return {q.w(), q.x(), q.y(), q.z()};
}

// (transform) => MJCF pos/quat
inline Pose ToPose(const Isometry3d& t) {
  Pose pose;
  pose.pos = {t.translation().x(), t.translation().y(), t.translation().z()};
  pose.quat = ToQuat(t.linear());
  return pose;
}

inline Vec3 ToVec3(const Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// mass, centre of mass and inertia about it, in some frame
struct MassPart {
  double mass = 0;
  Vector3d com = Vector3d::Zero();
  Matrix3d inertia = Matrix3d::Zero();
};

// (part, transform into a new frame) => the same part in that frame
inline MassPart Transform(const MassPart& part, const Isometry3d& t) {
  MassPart out;
  out.mass = part.mass;
  out.com = t * part.com;
  out.inertia = t.linear() * part.inertia * t.linear().transpose();
  return out;
}

// (parts in one frame) => their sum: total mass, common centre, inertia about it (parallel axis)
inline MassPart Combine(const std::vector<MassPart>& parts) {
  if (parts.size() == 1) return parts.front();
  MassPart total;
  for (const MassPart& p : parts) {
    total.mass += p.mass;
    total.com += p.mass * p.com;
  }
  total.com = total.mass > 0 ? Vector3d(total.com / total.mass) : parts.front().com;
  for (const MassPart& p : parts) {
    const Vector3d d = p.com - total.com;
    total.inertia +=
        p.inertia + p.mass * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose());
  }
  return total;
}

inline std::string Quoted(const std::string& name) { return "'" + name + "'"; }

// (float) => the double its shortest decimal text denotes (0.35f => 0.35, not 0.3499999940...)
inline double FloatValue(float value) {
  if (!std::isfinite(value)) return value;
  char buf[32];
  auto result = std::to_chars(buf, buf + sizeof(buf), value);
  double out = value;
  if (!ParseDouble(std::string_view(buf, result.ptr - buf), &out)) return value;
  return out;
}

// builds one MjcfModel; holds the URDF, the options and the bodies made so far
class Builder {
 public:
  Builder(const ParsedUrdf& urdf, const ConvertOptions& options, std::vector<std::string>* warnings)
      : urdf_(urdf), model_(*urdf.model), options_(options), warnings_(warnings) {}

  MjcfModel Build();

 private:
  [[noreturn]] void Fail(int line, const std::string& element, const std::string& message) const {
    throw ConvertError(urdf_.source, line, element, message);
  }
  [[noreturn]] void FailJoint(const urdf::Joint& j, const std::string& message) const {
    Fail(urdf_.lines.JointLine(j.name), "joint " + Quoted(j.name), message);
  }
  [[noreturn]] void FailLink(const std::string& link, const std::string& message) const {
    Fail(urdf_.lines.LinkLine(link), "link " + Quoted(link), message);
  }
  void Warn(const std::string& text) {
    if (warnings_) warnings_->push_back(urdf_.source + ": " + text);
  }
  std::string Name(const std::string& name) const { return options_.name_prefix + name; }

  // checks before anything is built
  void CheckOptions() const;
  void CheckJoint(const urdf::Joint& joint) const;
  void CheckMimic() const;
  void CheckLinkInertial(const urdf::Link& link) const;
  void CheckTree(const urdf::Link& root) const;
  void ApplyInertialPolicy();

  // the tree
  std::vector<urdf::JointSharedPtr> ChildJoints(const urdf::Link& link) const;
  bool IsFrameLink(const urdf::Link& link) const;
  int NewBody(int parent, const std::string& name, const Isometry3d& pose);
  void AddLink(const urdf::Link& link, int body, const Isometry3d& link_in_body);
  void AddJoints(const urdf::Joint& joint, int body);
  void AddGeometry(const urdf::Link& link, int body, const Isometry3d& link_in_body);
  void AddGeom(const urdf::Link& link, const urdf::Geometry* geometry, const urdf::Pose& origin,
               bool visual, int index, const urdf::Material* material, int body,
               const Isometry3d& link_in_body);
  std::string MeshAssetFor(const urdf::Link& link, const urdf::Mesh& mesh, int line);
  std::string MaterialAssetFor(const urdf::Material& material, const std::string& fallback_name);
  void FinishInertials();

  // the rest of the model
  void AddActuatorsAndSensors();
  void AddEqualities();
  // a gripper's pads and the grasp's solver options (GripOptions), after AddEqualities
  void AddGripContacts();
  void AddNumerics();
  void AddExcludes();
  void CheckUniqueNames() const;
  void SizeBuffers();

  const ParsedUrdf& urdf_;
  const urdf::ModelInterface& model_;
  const ConvertOptions& options_;
  std::vector<std::string>* warnings_;

  MjcfModel out_;
  std::vector<std::vector<MassPart>> mass_parts_;       // per body, in the body frame
  std::vector<std::string> body_first_link_;            // per body: the link it was made for
  std::map<std::string, int> link_body_;                // link name => body index
  std::map<std::string, size_t> joint_rank_;            // joint name => place in the document
  std::map<std::string, MassPart> computed_inertials_;  // --inertia-from-geometry results
  std::vector<const urdf::Joint*> actuated_;            // hinge/slide joints in document order
  std::map<std::string, std::vector<std::string>> mjcf_joints_;  // urdf joint => MJCF joints
  std::map<std::pair<std::string, Vec3>, std::string> mesh_assets_;
  std::map<std::string, std::array<double, 4>> material_assets_;
};

}  // namespace armenv::convert::builder
