#include "mjcf/convert/urdf_to_mjcf.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <set>

#include "mjcf/convert/error.h"
#include "mjcf/convert/mesh_files.h"
#include "mjcf/model/inertia.h"
#include "mjcf/text_io.h"

namespace armenv::convert {

namespace {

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
// eigenvalues of an inertia tensor this far below zero (relative to its trace) are rounding
constexpr double kInertiaRoundingTolerance = 1e-12;

bool Finite(double x) { return std::isfinite(x); }
bool Finite(const urdf::Vector3& v) { return Finite(v.x) && Finite(v.y) && Finite(v.z); }
bool Finite(const urdf::Pose& p) {
  return Finite(p.position) && Finite(p.rotation.x) && Finite(p.rotation.y) &&
         Finite(p.rotation.z) && Finite(p.rotation.w);
}

// (urdf pose) => the same rigid transform
Isometry3d ToIsometry(const urdf::Pose& p) {
  Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  q.normalize();
  Isometry3d t = Isometry3d::Identity();
  t.linear() = q.toRotationMatrix();
  t.translation() = Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

// (rotation) => unit quaternion w x y z with w >= 0; exact identity stays exact
Quat ToQuat(const Matrix3d& r) {
  if (r.isIdentity(0.0)) return {1, 0, 0, 0};
  Quaterniond q(r);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1;
  return {q.w(), q.x(), q.y(), q.z()};
}

// (transform) => MJCF pos/quat
Pose ToPose(const Isometry3d& t) {
  Pose pose;
  pose.pos = {t.translation().x(), t.translation().y(), t.translation().z()};
  pose.quat = ToQuat(t.linear());
  return pose;
}

Vec3 ToVec3(const Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// mass, centre of mass and inertia about it, in some frame
struct MassPart {
  double mass = 0;
  Vector3d com = Vector3d::Zero();
  Matrix3d inertia = Matrix3d::Zero();
};

// (part, transform into a new frame) => the same part in that frame
MassPart Transform(const MassPart& part, const Isometry3d& t) {
  MassPart out;
  out.mass = part.mass;
  out.com = t * part.com;
  out.inertia = t.linear() * part.inertia * t.linear().transpose();
  return out;
}

// (parts in one frame) => their sum: total mass, common centre, inertia about it (parallel axis)
MassPart Combine(const std::vector<MassPart>& parts) {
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

std::string Quoted(const std::string& name) { return "'" + name + "'"; }

// (float) => the double its shortest decimal text denotes (0.35f => 0.35, not 0.3499999940...)
double FloatValue(float value) {
  if (!std::isfinite(value)) return value;
  char buf[32];
  auto result = std::to_chars(buf, buf + sizeof(buf), value);
  double out = value;
  if (!ParseDouble(std::string_view(buf, result.ptr - buf), &out)) return value;
  return out;
}

}  // namespace

namespace {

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
  std::map<std::string, MassPart> computed_inertials_;  // --inertia-from-geometry results
  std::vector<const urdf::Joint*> actuated_;            // hinge/slide joints in document order
  std::map<std::string, std::vector<std::string>> mjcf_joints_;  // urdf joint => MJCF joints
  std::map<std::pair<std::string, Vec3>, std::string> mesh_assets_;
  std::map<std::string, std::array<double, 4>> material_assets_;
};

void Builder::CheckOptions() const {
  const SimOptions& sim = options_.sim;
  if (!(sim.timestep > 0) || !Finite(sim.timestep)) {
    Fail(0, "option timestep", "must be a positive number, got " + FormatDouble(sim.timestep));
  }
  if (sim.integrator != "Euler" && sim.integrator != "RK4" && sim.integrator != "implicit") {
    Fail(0, "option integrator", "must be Euler, RK4 or implicit, got '" + sim.integrator + "'");
  }
  for (double g : sim.gravity) {
    if (!Finite(g)) Fail(0, "option gravity", "must be finite");
  }
  if (!(options_.geometry_density > 0) || !Finite(options_.geometry_density)) {
    Fail(0, "option density", "must be a positive number");
  }
  if (options_.actuators == ActuatorPolicy::kPosition &&
      (!(options_.position_kp > 0) || !Finite(options_.position_kp))) {
    Fail(0, "option kp", "must be a positive number");
  }
}

void Builder::CheckJoint(const urdf::Joint& j) const {
  // every number finite
  if (!Finite(j.parent_to_joint_origin_transform)) FailJoint(j, "<origin> is not finite");
  if (!Finite(j.axis)) FailJoint(j, "<axis> is not finite");
  if (j.limits) {
    const auto& l = *j.limits;
    if (!Finite(l.lower) || !Finite(l.upper) || !Finite(l.effort) || !Finite(l.velocity)) {
      FailJoint(j, "<limit> is not finite");
    }
    if (l.effort < 0) FailJoint(j, "<limit> effort is negative (" + FormatDouble(l.effort) + ")");
    if (l.velocity < 0) {
      FailJoint(j, "<limit> velocity is negative (" + FormatDouble(l.velocity) + ")");
    }
  }
  if (j.dynamics) {
    if (!Finite(j.dynamics->damping) || !Finite(j.dynamics->friction)) {
      FailJoint(j, "<dynamics> is not finite");
    }
    if (j.dynamics->damping < 0) FailJoint(j, "<dynamics> damping is negative");
    if (j.dynamics->friction < 0) FailJoint(j, "<dynamics> friction is negative");
  }
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::PRISMATIC:
      if (!j.limits) FailJoint(j, "a revolute or prismatic joint needs <limit>");
      if (j.limits->lower == 0 && j.limits->upper == 0) {
        // <limit> without lower/upper: URDF's defaults; read as unlimited, as MuJoCo's own
        // importer and Bullet's do
        break;
      }
      if (!(j.limits->lower < j.limits->upper)) {
        FailJoint(j, "<limit> lower (" + FormatDouble(j.limits->lower) + ") must be below upper (" +
                         FormatDouble(j.limits->upper) +
                         "); use a fixed joint for a joint that cannot move");
      }
      [[fallthrough]];
    case urdf::Joint::CONTINUOUS:
    case urdf::Joint::PLANAR: {
      const double norm =
          std::sqrt(j.axis.x * j.axis.x + j.axis.y * j.axis.y + j.axis.z * j.axis.z);
      if (norm < kMinAxisNorm) FailJoint(j, "<axis> is zero");
      break;
    }
    case urdf::Joint::FIXED:
    case urdf::Joint::FLOATING:
      break;
    default:
      FailJoint(j, "unknown joint type");
  }
  if (j.mimic && (j.type == urdf::Joint::FIXED || j.type == urdf::Joint::FLOATING ||
                  j.type == urdf::Joint::PLANAR)) {
    FailJoint(j, "<mimic> on a fixed, floating or planar joint");
  }
}

void Builder::CheckMimic() const {
  for (const std::string& name : urdf_.lines.joint_order) {
    auto it = model_.joints_.find(name);
    if (it == model_.joints_.end() || !it->second->mimic) continue;
    const urdf::Joint& j = *it->second;
    const urdf::JointMimic& mimic = *j.mimic;
    if (!Finite(mimic.multiplier) || !Finite(mimic.offset)) FailJoint(j, "<mimic> is not finite");
    // the mimicked joint must exist and move
    auto target = model_.joints_.find(mimic.joint_name);
    if (target == model_.joints_.end()) {
      FailJoint(j, "<mimic> names joint " + Quoted(mimic.joint_name) + ", which does not exist");
    }
    const int type = target->second->type;
    if (type == urdf::Joint::FIXED || type == urdf::Joint::FLOATING ||
        type == urdf::Joint::PLANAR) {
      FailJoint(j, "<mimic> names joint " + Quoted(mimic.joint_name) +
                       ", which is fixed, floating or planar");
    }
    // follow the chain of mimics: it must end at a joint that mimics nothing
    std::vector<std::string> path{name};
    std::set<std::string> seen{name};
    const urdf::Joint* at = &j;
    while (at->mimic) {
      const std::string next = at->mimic->joint_name;
      path.push_back(next);
      if (seen.count(next)) {
        std::string chain;
        for (size_t k = 0; k < path.size(); ++k) chain += (k ? " -> " : "") + path[k];
        FailJoint(j, "mimic cycle: " + chain);
      }
      seen.insert(next);
      auto n = model_.joints_.find(next);
      if (n == model_.joints_.end()) break;
      at = n->second.get();
    }
  }
}

void Builder::CheckLinkInertial(const urdf::Link& link) const {
  if (!link.inertial) return;
  const urdf::Inertial& in = *link.inertial;
  const double values[] = {in.mass, in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz};
  for (double v : values) {
    if (!Finite(v)) FailLink(link.name, "<inertial> is not finite");
  }
  if (!Finite(in.origin)) FailLink(link.name, "<inertial> <origin> is not finite");
  if (in.mass < 0)
    FailLink(link.name, "<inertial> mass is negative (" + FormatDouble(in.mass) + ")");
}

std::vector<urdf::JointSharedPtr> Builder::ChildJoints(const urdf::Link& link) const {
  // document order, so the MJCF reads like the URDF
  std::vector<urdf::JointSharedPtr> joints = link.child_joints;
  std::map<std::string, size_t> order;
  for (size_t i = 0; i < urdf_.lines.joint_order.size(); ++i) {
    order.emplace(urdf_.lines.joint_order[i], i);
  }
  std::stable_sort(joints.begin(), joints.end(),
                   [&](const urdf::JointSharedPtr& a, const urdf::JointSharedPtr& b) {
                     return order[a->name] < order[b->name];
                   });
  return joints;
}

bool Builder::IsFrameLink(const urdf::Link& link) const {
  return !link.inertial && link.visual_array.empty() && link.collision_array.empty() &&
         link.child_joints.empty();
}

void Builder::ApplyInertialPolicy() {
  // --inertia-from-geometry: every link without <inertial> gets one from its collision shapes
  if (options_.inertia_from_geometry) {
    const double rho = options_.geometry_density;
    for (const auto& [name, link] : model_.links_) {
      if (link->inertial || link->collision_array.empty()) continue;
      std::vector<MassPart> parts;
      for (const auto& c : link->collision_array) {
        if (!c->geometry) continue;
        // uniform solids about their centre (mjcf/model): box, cylinder along z, sphere
        const urdf::Geometry& g = *c->geometry;
        model::MassProperties solid;
        if (g.type == urdf::Geometry::BOX) {
          const auto& d = static_cast<const urdf::Box&>(g).dim;
          solid = model::UniformBox(Vector3d(d.x, d.y, d.z), rho);
        } else if (g.type == urdf::Geometry::CYLINDER) {
          const auto& cyl = static_cast<const urdf::Cylinder&>(g);
          solid = model::UniformCylinder(cyl.radius, cyl.length, model::Axis::kZ, rho);
        } else if (g.type == urdf::Geometry::SPHERE) {
          solid = model::UniformSphere(static_cast<const urdf::Sphere&>(g).radius, rho);
        } else {
          FailLink(name,
                   "--inertia-from-geometry cannot compute an inertia from mesh geometry; "
                   "give the link an <inertial>");
        }
        MassPart p;
        p.mass = solid.mass;
        p.com = solid.com;
        p.inertia = solid.inertia;
        parts.push_back(Transform(p, ToIsometry(c->origin)));
      }
      if (!parts.empty()) computed_inertials_[name] = Combine(parts);
    }
  }
  // every moving link, with the links fixed to it, must carry mass
  for (const auto& [name, joint] : model_.joints_) {
    if (joint->type == urdf::Joint::FIXED) continue;
    std::function<bool(const urdf::Link&)> has_mass = [&](const urdf::Link& link) {
      if (link.inertial || computed_inertials_.count(link.name)) return true;
      for (const auto& cj : link.child_joints) {
        if (cj->type != urdf::Joint::FIXED) continue;
        auto child = model_.links_.find(cj->child_link_name);
        if (child != model_.links_.end() && has_mass(*child->second)) return true;
      }
      return false;
    };
    auto child = model_.links_.find(joint->child_link_name);
    if (child == model_.links_.end()) continue;
    if (!has_mass(*child->second)) {
      FailLink(child->first, "moved by joint " + Quoted(name) +
                                 " but has no <inertial> (nor does any link fixed to it)" +
                                 (options_.inertia_from_geometry
                                      ? " and no collision geometry to compute one from"
                                      : "; add one, or pass --inertia-from-geometry"));
    }
  }
}

int Builder::NewBody(int parent, const std::string& name, const Isometry3d& pose) {
  Body body;
  body.name = Name(name);
  body.parent = parent;
  body.pose = ToPose(pose);
  out_.bodies.push_back(body);
  mass_parts_.emplace_back();
  body_first_link_.push_back(name);
  const int index = static_cast<int>(out_.bodies.size()) - 1;
  if (parent >= 0) out_.bodies[parent].children.push_back(index);
  return index;
}

void Builder::AddLink(const urdf::Link& link, int body, const Isometry3d& link_in_body) {
  link_body_[link.name] = body;
  // mass: the URDF's inertial (rotated into the body frame), or the computed one
  MassPart part;
  bool has_part = false;
  if (link.inertial) {
    const urdf::Inertial& in = *link.inertial;
    const Isometry3d frame = ToIsometry(in.origin);
    Matrix3d inertia;
    inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    MassPart local;
    local.mass = in.mass;
    local.com = frame.translation();
    local.inertia = frame.linear() * inertia * frame.linear().transpose();
    part = Transform(local, link_in_body);
    has_part = true;
  } else if (auto it = computed_inertials_.find(link.name); it != computed_inertials_.end()) {
    part = Transform(it->second, link_in_body);
    has_part = true;
  }
  if (has_part) {
    if (body == 0) {
      if (part.mass > 0) Warn("link '" + link.name + "' is part of the world: its mass is ignored");
    } else {
      mass_parts_[body].push_back(part);
    }
  }
  AddGeometry(link, body, link_in_body);

  // children, in document order
  for (const urdf::JointSharedPtr& joint : ChildJoints(link)) {
    auto child_it = model_.links_.find(joint->child_link_name);
    if (child_it == model_.links_.end()) FailJoint(*joint, "child link not found");
    const urdf::Link& child = *child_it->second;
    if (child.name == "world" && options_.name_prefix.empty()) {
      FailLink(child.name, "only the root link may be named 'world' (MuJoCo's world body)");
    }
    const Isometry3d child_in_body =
        link_in_body * ToIsometry(joint->parent_to_joint_origin_transform);
    if (joint->type == urdf::Joint::FIXED && options_.fuse_fixed) {
      // fused: the child's content lands in this body; a bare frame becomes a site
      if (IsFrameLink(child)) {
        out_.bodies[body].sites.push_back({Name(child.name), ToPose(child_in_body)});
      }
      AddLink(child, body, child_in_body);
      continue;
    }
    if (joint->type == urdf::Joint::FLOATING && body != 0) {
      FailJoint(*joint,
                "a floating joint becomes a MuJoCo free joint, which needs a body "
                "attached to the world; parent link " +
                    Quoted(joint->parent_link_name) + " is not the world");
    }
    const int child_body = NewBody(body, child.name, child_in_body);
    AddJoints(*joint, child_body);
    if (joint->type == urdf::Joint::FIXED && IsFrameLink(child)) {
      out_.bodies[child_body].sites.push_back({Name(child.name), Pose{}});
    }
    AddLink(child, child_body, Isometry3d::Identity());
  }
}

void Builder::AddJoints(const urdf::Joint& j, int body) {
  if (j.type == urdf::Joint::FIXED) return;
  Joint joint;
  joint.name = Name(j.name);
  Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
  if (j.type != urdf::Joint::FLOATING) axis.normalize();
  joint.axis = ToVec3(axis);
  if (j.dynamics) {
    joint.damping = j.dynamics->damping;
    joint.frictionloss = j.dynamics->friction;
  }
  if (j.limits) {
    joint.effort = j.limits->effort;
    joint.velocity = j.limits->velocity;
  }
  joint.mimic = static_cast<bool>(j.mimic);
  std::vector<Joint>& joints = out_.bodies[body].joints;
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::PRISMATIC:
      joint.kind = j.type == urdf::Joint::REVOLUTE ? JointKind::kHinge : JointKind::kSlide;
      joint.limited = !(j.limits->lower == 0 && j.limits->upper == 0);
      if (!joint.limited) {
        Warn("joint '" + j.name + "': <limit> has no lower/upper (both 0): the joint is unlimited");
      }
      joint.range_lower = j.limits->lower;
      joint.range_upper = j.limits->upper;
      joints.push_back(joint);
      break;
    case urdf::Joint::CONTINUOUS:
      // URDF: a continuous joint has no position limits, whatever its <limit> says
      joint.kind = JointKind::kHinge;
      if (j.limits && (j.limits->lower != 0 || j.limits->upper != 0)) {
        Warn("continuous joint '" + j.name +
             "': <limit> lower/upper ignored (URDF continuous "
             "joints have no position limits)");
      }
      joints.push_back(joint);
      break;
    case urdf::Joint::FLOATING:
      joint.kind = JointKind::kFree;
      joints.push_back(joint);
      break;
    case urdf::Joint::PLANAR: {
      // motion in the plane normal to the axis: two slides in the plane and a hinge about it
      const Vector3d helper = std::abs(axis.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
      const Vector3d u = axis.cross(helper).normalized();
      const Vector3d v = axis.cross(u);
      Joint tx = joint, ty = joint, rz = joint;
      tx.name = Name(j.name + "_tx");
      tx.kind = JointKind::kSlide;
      tx.axis = ToVec3(u);
      ty.name = Name(j.name + "_ty");
      ty.kind = JointKind::kSlide;
      ty.axis = ToVec3(v);
      rz.name = Name(j.name + "_rz");
      rz.kind = JointKind::kHinge;
      joints.push_back(tx);
      joints.push_back(ty);
      joints.push_back(rz);
      Warn("planar joint '" + j.name + "' became slide joints '" + tx.name + "', '" + ty.name +
           "' and hinge '" + rz.name + "'");
      break;
    }
    default:
      FailJoint(j, "unknown joint type");
  }
  for (const Joint& made : joints) mjcf_joints_[j.name].push_back(made.name);
}

void Builder::AddGeometry(const urdf::Link& link, int body, const Isometry3d& link_in_body) {
  for (size_t i = 0; i < link.collision_array.size(); ++i) {
    const auto& c = link.collision_array[i];
    AddGeom(link, c->geometry.get(), c->origin, false, static_cast<int>(i), nullptr, body,
            link_in_body);
  }
  if (options_.discard_visuals) return;
  for (size_t i = 0; i < link.visual_array.size(); ++i) {
    const auto& v = link.visual_array[i];
    AddGeom(link, v->geometry.get(), v->origin, true, static_cast<int>(i), v->material.get(), body,
            link_in_body);
  }
}

void Builder::AddGeom(const urdf::Link& link, const urdf::Geometry* geometry,
                      const urdf::Pose& origin, bool visual, int index,
                      const urdf::Material* material, int body, const Isometry3d& link_in_body) {
  const char* kind = visual ? "visual" : "collision";
  // where the element is, for messages
  const auto& lines = visual ? urdf_.lines.visual_lines : urdf_.lines.collision_lines;
  int line = urdf_.lines.LinkLine(link.name);
  if (auto it = lines.find(link.name); it != lines.end() && index < int(it->second.size())) {
    line = it->second[index];
  }
  const std::string element = "link " + Quoted(link.name) + " <" + kind + ">";
  if (!geometry) Fail(line, element, "has no geometry");
  if (!Finite(origin)) Fail(line, element, "<origin> is not finite");

  Geom geom;
  geom.name = Name(link.name + "_" + kind + "_" + std::to_string(index));
  geom.visual = visual;
  geom.pose = ToPose(link_in_body * ToIsometry(origin));
  auto positive = [&](double v, const char* what) {
    if (!(v > 0) || !Finite(v)) {
      Fail(line, element, std::string(what) + " must be positive, got " + FormatDouble(v));
    }
  };
  switch (geometry->type) {
    case urdf::Geometry::BOX: {
      const auto& d = static_cast<const urdf::Box*>(geometry)->dim;
      positive(d.x, "<box> size x");
      positive(d.y, "<box> size y");
      positive(d.z, "<box> size z");
      geom.kind = GeomKind::kBox;
      geom.size = {d.x / 2, d.y / 2, d.z / 2};
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto* c = static_cast<const urdf::Cylinder*>(geometry);
      positive(c->radius, "<cylinder> radius");
      positive(c->length, "<cylinder> length");
      geom.kind = GeomKind::kCylinder;
      geom.size = {c->radius, c->length / 2, 0};
      break;
    }
    case urdf::Geometry::SPHERE: {
      const double r = static_cast<const urdf::Sphere*>(geometry)->radius;
      positive(r, "<sphere> radius");
      geom.kind = GeomKind::kSphere;
      geom.size = {r, 0, 0};
      break;
    }
    case urdf::Geometry::MESH:
      geom.kind = GeomKind::kMesh;
      geom.mesh = MeshAssetFor(link, *static_cast<const urdf::Mesh*>(geometry), line);
      break;
    default:
      Fail(line, element, "unknown geometry type");
  }
  if (material) {
    geom.material =
        MaterialAssetFor(*material, link.name + "_" + kind + "_" + std::to_string(index));
  }
  out_.bodies[body].geoms.push_back(geom);
}

std::string Builder::MeshAssetFor(const urdf::Link& link, const urdf::Mesh& mesh, int line) {
  const std::string element =
      "link " + Quoted(link.name) + " <mesh filename=\"" + mesh.filename + "\">";
  if (!Finite(mesh.scale) || mesh.scale.x == 0 || mesh.scale.y == 0 || mesh.scale.z == 0) {
    Fail(line, element, "scale must be finite and non-zero");
  }
  // find the file: --package-path, ROS_PACKAGE_PATH, the URDF's folder
  MeshSearch search;
  search.urdf_directory = urdf_.directory;
  search.package_paths = options_.package_paths;
  if (options_.use_ros_package_path) {
    if (const char* ros = std::getenv("ROS_PACKAGE_PATH")) {
      for (const std::string& p : SplitPathList(ros)) search.package_paths.push_back(p);
    }
  }
  // a format MuJoCo cannot read is the first thing to say, whether or not the file is there
  const std::string stem_name = std::filesystem::path(mesh.filename).filename().string();
  if (std::string problem = CheckMeshFormat(mesh.filename); !problem.empty()) {
    Fail(line, element, stem_name + ": " + problem);
  }
  std::string why;
  const std::string path = ResolveMeshFile(mesh.filename, search, &why);
  if (path.empty()) Fail(line, element, "mesh file " + why);
  if (std::string problem = CheckMeshFile(path); !problem.empty()) {
    Fail(line, element, std::filesystem::path(path).filename().string() + ": " + problem);
  }
  // one asset per (file, scale)
  const Vec3 scale{mesh.scale.x, mesh.scale.y, mesh.scale.z};
  auto key = std::make_pair(path, scale);
  if (auto it = mesh_assets_.find(key); it != mesh_assets_.end()) return it->second;
  std::string stem = std::filesystem::path(path).stem().string();
  std::string name = Name(stem);
  std::set<std::string> taken;
  for (const MeshAsset& m : out_.meshes) taken.insert(m.name);
  for (int k = 1; taken.count(name); ++k) name = Name(stem + "_" + std::to_string(k));
  MeshAsset asset;
  asset.name = name;
  asset.scale = scale;
  asset.file = path;
  if (!options_.mesh_base_directory.empty()) {
    std::error_code ec;
    std::filesystem::path base = std::filesystem::absolute(options_.mesh_base_directory, ec);
    if (!ec) {
      std::filesystem::path relative =
          std::filesystem::path(path).lexically_relative(base.lexically_normal());
      if (!relative.empty()) asset.file = relative.string();
    }
  }
  out_.meshes.push_back(asset);
  mesh_assets_[key] = name;
  return name;
}

std::string Builder::MaterialAssetFor(const urdf::Material& material,
                                      const std::string& fallback_name) {
  // urdfdom keeps colours as float: take each float's shortest text, not its double expansion
  const urdf::Color& c = material.color;
  std::array<double, 4> rgba{FloatValue(c.r), FloatValue(c.g), FloatValue(c.b), FloatValue(c.a)};
  for (double v : rgba) {
    if (!Finite(v)) FailLink(fallback_name, "material colour is not finite");
  }
  if (!material.texture_filename.empty()) {
    Warn("material '" + material.name + "': texture '" + material.texture_filename +
         "' is not converted");
    if (rgba == std::array<double, 4>{0, 0, 0, 0}) return "";
  }
  // one asset per name; the same name with another colour gets a suffix
  const std::string base = material.name.empty() ? fallback_name + "_material" : material.name;
  std::string name = Name(base);
  for (int k = 1;; ++k) {
    auto it = material_assets_.find(name);
    if (it == material_assets_.end()) {
      material_assets_[name] = rgba;
      out_.materials.push_back({name, rgba});
      return name;
    }
    if (it->second == rgba) return name;
    name = Name(base + "_" + std::to_string(k));
  }
}

void Builder::FinishInertials() {
  for (size_t b = 1; b < out_.bodies.size(); ++b) {
    if (mass_parts_[b].empty()) continue;
    const MassPart total = Combine(mass_parts_[b]);
    const std::string& link = body_first_link_[b];
    Inertial inertial;
    inertial.mass = total.mass;
    inertial.pos = ToVec3(total.com);
    // principal axes: exact when the tensor is already diagonal in the body frame
    const Matrix3d& t = total.inertia;
    const bool diagonal = t(0, 1) == 0 && t(0, 2) == 0 && t(1, 2) == 0 && t(1, 0) == 0 &&
                          t(2, 0) == 0 && t(2, 1) == 0;
    Vector3d moments;
    if (diagonal) {
      moments = t.diagonal();
    } else {
      Eigen::SelfAdjointEigenSolver<Matrix3d> eig(0.5 * (t + t.transpose()));
      moments = eig.eigenvalues();
      Matrix3d axes = eig.eigenvectors();
      if (axes.determinant() < 0) axes.col(2) *= -1;
      inertial.quat = ToQuat(axes);
    }
    // physically possible: positive semi-definite, triangle inequality (MuJoCo checks both)
    const double scale = std::max(1.0, std::abs(moments.sum()));
    for (int k = 0; k < 3; ++k) {
      if (moments[k] < 0 && moments[k] > -kInertiaRoundingTolerance * scale) moments[k] = 0;
      if (moments[k] < 0) {
        FailLink(link, "inertia is not positive semi-definite (principal moments " +
                           FormatDouble(moments[0]) + ", " + FormatDouble(moments[1]) + ", " +
                           FormatDouble(moments[2]) + ")");
      }
    }
    for (int k = 0; k < 3; ++k) {
      if (moments[k] > moments[(k + 1) % 3] + moments[(k + 2) % 3]) {
        FailLink(link, "principal moments of inertia " + FormatDouble(moments[0]) + ", " +
                           FormatDouble(moments[1]) + ", " + FormatDouble(moments[2]) +
                           " violate the triangle inequality (A + B >= C)");
      }
    }
    inertial.diaginertia = ToVec3(moments);
    out_.bodies[b].inertial = inertial;
  }
}

void Builder::AddActuatorsAndSensors() {
  for (const urdf::Joint* j : actuated_) {
    for (const std::string& mjcf_joint : mjcf_joints_[j->name]) {
      const Joint* joint = nullptr;
      for (const Body& b : out_.bodies) {
        for (const Joint& candidate : b.joints) {
          if (candidate.name == mjcf_joint) joint = &candidate;
        }
      }
      if (!joint || joint->kind == JointKind::kFree) continue;
      if (options_.sensors) {
        out_.sensors.push_back({mjcf_joint + "_pos", SensorKind::kJointPos, mjcf_joint});
        out_.sensors.push_back({mjcf_joint + "_vel", SensorKind::kJointVel, mjcf_joint});
      }
      // mimic joints follow their constraint and get no actuator
      if (joint->mimic || options_.actuators == ActuatorPolicy::kNone) continue;
      Actuator a;
      a.name = mjcf_joint;
      a.joint = mjcf_joint;
      const double effort = joint->effort;
      if (options_.actuators == ActuatorPolicy::kMotor) {
        a.kind = ActuatorKind::kMotor;
        if (effort > 0) {
          a.ctrl_limited = true;
          a.ctrl_lower = -effort;
          a.ctrl_upper = effort;
        } else {
          Warn("joint '" + j->name + "' has no effort limit: its motor is unlimited");
        }
      } else {
        a.kind = ActuatorKind::kPosition;
        a.kp = options_.position_kp;
        if (joint->limited) {
          a.ctrl_limited = true;
          a.ctrl_lower = joint->range_lower;
          a.ctrl_upper = joint->range_upper;
        }
        if (effort > 0) {
          a.force_limited = true;
          a.force_lower = -effort;
          a.force_upper = effort;
        }
      }
      out_.actuators.push_back(a);
    }
  }
  if (options_.sensors) {
    for (const Actuator& a : out_.actuators) {
      out_.sensors.push_back({a.name + "_force", SensorKind::kActuatorFrc, a.name});
    }
  }
}

void Builder::AddEqualities() {
  for (const urdf::Joint* j : actuated_) {
    if (!j->mimic) continue;
    JointEquality q;
    q.name = Name(j->name + "_mimic");
    q.joint1 = Name(j->name);
    q.joint2 = Name(j->mimic->joint_name);
    q.offset = j->mimic->offset;
    q.multiplier = j->mimic->multiplier;
    out_.equalities.push_back(q);
  }
}

void Builder::AddNumerics() {
  // URDF velocity limits, for the environment to enforce
  for (const urdf::Joint* j : actuated_) {
    if (!j->limits || !(j->limits->velocity > 0)) continue;
    for (const std::string& mjcf_joint : mjcf_joints_[j->name]) {
      out_.numerics.push_back({"armenv_velocity_limit_" + mjcf_joint, {j->limits->velocity}});
    }
  }
  if (!options_.controllers) return;
  // PID gains: p i d i_clamp_min i_clamp_max antiwindup, in the controllers file's order
  const ControllersConfig& c = *options_.controllers;
  for (const JointPositionControllerConfig& pc : c.position_controllers) {
    const std::string element = "controller " + Quoted(pc.name);
    auto fail = [&](const std::string& message) {
      throw ConvertError(c.source, pc.line, element, message);
    };
    auto it = model_.joints_.find(pc.joint);
    if (it == model_.joints_.end()) {
      fail("joint " + Quoted(pc.joint) + " is not in " + urdf_.source);
    }
    const int type = it->second->type;
    if (type == urdf::Joint::FIXED || type == urdf::Joint::FLOATING ||
        type == urdf::Joint::PLANAR || it->second->mimic) {
      fail("joint " + Quoted(pc.joint) +
           " is fixed, floating, planar or a mimic joint and has no actuator");
    }
    const PidGains& pid = pc.pid;
    for (double g : {pid.p, pid.i, pid.d, pid.i_clamp_min, pid.i_clamp_max}) {
      if (!Finite(g)) fail("gains are not finite");
    }
    out_.numerics.push_back(
        {"armenv_pid_" + Name(pc.joint),
         {pid.p, pid.i, pid.d, pid.i_clamp_min, pid.i_clamp_max, pid.antiwindup ? 1.0 : 0.0}});
  }
  for (const std::string& w : c.warnings) Warn("controllers: " + w);
  if (!c.joint_state_controllers.empty()) {
    out_.numerics.push_back(
        {"armenv_publish_rate", {c.joint_state_controllers.front().publish_rate}});
  }
}

void Builder::AddExcludes() {
  std::set<std::pair<int, int>> done;
  for (const std::string& name : urdf_.lines.joint_order) {
    auto it = model_.joints_.find(name);
    if (it == model_.joints_.end()) continue;
    auto parent = link_body_.find(it->second->parent_link_name);
    auto child = link_body_.find(it->second->child_link_name);
    if (parent == link_body_.end() || child == link_body_.end()) continue;
    if (parent->second == child->second) continue;
    if (!done.insert({parent->second, child->second}).second) continue;
    const std::string body1 = parent->second == 0 ? "world" : out_.bodies[parent->second].name;
    out_.excludes.push_back({body1, out_.bodies[child->second].name});
  }
}

void Builder::SizeBuffers() {
  // contacts: a few per colliding geom; constraint rows: pyramid edges per contact, plus
  // joint limits and equalities
  int collision_geoms = 0, joints = 0;
  for (const Body& b : out_.bodies) {
    for (const Geom& g : b.geoms) collision_geoms += g.visual ? 0 : 1;
    joints += static_cast<int>(b.joints.size());
  }
  SimOptions& sim = out_.options;
  if (sim.nconmax <= 0) sim.nconmax = std::max(kMinContacts, kContactsPerGeom * collision_geoms);
  if (sim.njmax <= 0) {
    sim.njmax = std::max(kMinConstraintRows, kRowsPerContact * sim.nconmax + 2 * joints +
                                                 6 * static_cast<int>(out_.equalities.size()));
  }
}

void Builder::CheckUniqueNames() const {
  auto check = [&](const std::string& kind, const std::vector<std::string>& names) {
    std::set<std::string> seen;
    for (const std::string& n : names) {
      if (!seen.insert(n).second) {
        Fail(0, kind + " " + Quoted(n), "two MJCF " + kind + "s would have this name");
      }
    }
  };
  std::vector<std::string> bodies, joints, geoms, sites;
  for (size_t b = 1; b < out_.bodies.size(); ++b) {
    const Body& body = out_.bodies[b];
    bodies.push_back(body.name);
    for (const Joint& j : body.joints) joints.push_back(j.name);
    for (const Site& s : body.sites) sites.push_back(s.name);
  }
  for (const Body& body : out_.bodies) {
    for (const Geom& g : body.geoms) geoms.push_back(g.name);
  }
  for (const Site& s : out_.bodies[0].sites) sites.push_back(s.name);
  check("body", bodies);
  check("joint", joints);
  check("geom", geoms);
  check("site", sites);
}

MjcfModel Builder::Build() {
  CheckOptions();
  // the joints, in document order
  for (const std::string& name : urdf_.lines.joint_order) {
    auto it = model_.joints_.find(name);
    if (it != model_.joints_.end()) CheckJoint(*it->second);
  }
  CheckMimic();
  for (const auto& [name, link] : model_.links_) CheckLinkInertial(*link);
  ApplyInertialPolicy();

  out_.model_name = options_.model_name.empty() ? model_.name_ : options_.model_name;
  if (out_.model_name.empty()) out_.model_name = "robot";
  out_.banner = options_.banner;
  out_.options = options_.sim;

  // the world body; the root link is either it (a link named "world") or its one child
  const urdf::LinkConstSharedPtr root = model_.getRoot();
  if (!root) Fail(urdf_.lines.robot_line, "<robot>", "has no root link");
  Body world;
  world.name = "world";
  out_.bodies.push_back(world);
  mass_parts_.emplace_back();
  body_first_link_.push_back(root->name);
  if (root->name == "world") {
    if (options_.floating_base) {
      FailLink("world", "--floating-base: the root link is 'world', fixed by the URDF itself");
    }
    AddLink(*root, 0, Isometry3d::Identity());
  } else {
    const int base = NewBody(0, root->name, Isometry3d::Identity());
    if (options_.floating_base) {
      Joint free;
      free.name = Name("floating_base");
      free.kind = JointKind::kFree;
      out_.bodies[base].joints.push_back(free);
    }
    AddLink(*root, base, Isometry3d::Identity());
  }
  FinishInertials();

  // joints that become MJCF hinge/slide joints, in document order
  for (const std::string& name : urdf_.lines.joint_order) {
    auto it = model_.joints_.find(name);
    if (it == model_.joints_.end()) continue;
    const int type = it->second->type;
    if (type == urdf::Joint::FIXED || type == urdf::Joint::FLOATING) continue;
    actuated_.push_back(it->second.get());
  }
  AddActuatorsAndSensors();
  AddEqualities();
  AddNumerics();
  if (options_.exclude_adjacent_contacts) AddExcludes();
  CheckUniqueNames();
  SizeBuffers();
  return out_;
}

}  // namespace

MjcfModel BuildMjcfModel(const ParsedUrdf& urdf, const ConvertOptions& options,
                         std::vector<std::string>* warnings) {
  return Builder(urdf, options, warnings).Build();
}

}  // namespace armenv::convert
