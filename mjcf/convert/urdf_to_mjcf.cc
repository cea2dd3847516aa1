// Stage 2 of the converter: the checks made before anything is built, the walk over the tree
// (Builder::Build) and BuildMjcfModel; the rest of the Builder is in urdf_to_mjcf_bodies.cc and
// urdf_to_mjcf_actuators.cc (see urdf_to_mjcf_builder.h).
#include "mjcf/convert/urdf_to_mjcf.h"

#include "mjcf/convert/urdf_to_mjcf_builder.h"

namespace armenv::convert {
namespace builder {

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
  for (double bound : {options_.bound_mass, options_.bound_inertia}) {
    if (!(bound >= 0) || !Finite(bound)) {
      Fail(0, bound == options_.bound_mass ? "option bound-mass" : "option bound-inertia",
           "must be a number >= 0, got " + FormatDouble(bound));
    }
  }
  if (options_.bound_mass > kMaxMass || options_.bound_inertia > kMaxInertia) {
    Fail(0, "option bound-mass/bound-inertia",
         "must be at most " + FormatDouble(kMaxMass) + " kg and " + FormatDouble(kMaxInertia) +
             " kg.m^2");
  }
  if (options_.actuators == ActuatorPolicy::kPosition &&
      (!(options_.position_kp > 0) || !Finite(options_.position_kp))) {
    Fail(0, "option kp", "must be a positive number");
  }
}

void Builder::CheckJoint(const urdf::Joint& j) const {
  // every number finite
  if (!Finite(j.parent_to_joint_origin_transform)) FailJoint(j, "<origin> is not finite");
  if (!WithinLength(j.parent_to_joint_origin_transform.position)) {
    FailJoint(j, "<origin> xyz is beyond " + FormatDouble(kMaxLength) + " m");
  }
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
  if (in.mass > kMaxMass) {
    FailLink(link.name, "<inertial> mass " + FormatDouble(in.mass) + " is beyond " +
                            FormatDouble(kMaxMass) + " kg");
  }
  for (double v : {in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz}) {
    if (std::abs(v) > kMaxInertia) {
      FailLink(link.name, "<inertia> entry " + FormatDouble(v) + " is beyond " +
                              FormatDouble(kMaxInertia) + " kg.m^2");
    }
  }
  if (!WithinLength(in.origin.position)) {
    FailLink(link.name, "<inertial> <origin> xyz is beyond " + FormatDouble(kMaxLength) + " m");
  }
}

void Builder::CheckTree(const urdf::Link& root) const {
  // every link must hang from the root: urdfdom accepts a loop of joints that leaves its links
  // without a way up to the root (and then takes a lone unattached link as the root)
  std::set<std::string> reached{root.name};
  std::vector<std::pair<const urdf::Link*, int>> stack{{&root, 1}};  // (link, its depth)
  while (!stack.empty()) {
    const auto [link, depth] = stack.back();
    stack.pop_back();
    // the tree is walked recursively below: bound its depth (measured fine at 10000 links)
    if (depth > kMaxTreeDepth) {
      FailLink(link->name, "is " + std::to_string(depth) +
                               " links deep in the tree; the converter takes at most " +
                               std::to_string(kMaxTreeDepth));
    }
    for (const urdf::LinkSharedPtr& child : link->child_links) {
      if (child && reached.insert(child->name).second) stack.push_back({child.get(), depth + 1});
    }
  }
  if (reached.size() == model_.links_.size()) return;
  // the first unreached link in document order: its parents lead around a loop
  for (const std::string& name : urdf_.lines.link_order) {
    if (reached.count(name)) continue;
    auto it = model_.links_.find(name);
    if (it == model_.links_.end()) continue;
    std::vector<std::string> path;
    std::map<std::string, size_t> at;
    const urdf::Link* link = it->second.get();
    while (link && !at.count(link->name)) {
      at.emplace(link->name, path.size());
      path.push_back(link->name);
      link = link->getParent().get();
    }
    const std::string unattached = root.child_joints.empty() && model_.links_.size() > 1
                                       ? "; link " + Quoted(root.name) +
                                             ", the only one without a parent, is attached to "
                                             "nothing"
                                       : "";
    if (link) {
      // path[k + 1] is the parent of path[k]; the loop is path[s..], closed by the parent joint
      // of path[s]: print it parent -> child, from path[s] round to itself
      const size_t s = at[link->name];
      std::string loop = path[s];
      for (size_t k = path.size(); k-- > s;) loop += " -> " + path[k];
      const urdf::Link& first = *model_.links_.at(path[s]);
      const std::string message = "closes a loop of joints " + loop +
                                  " (a URDF is a tree; these links never reach the root link " +
                                  Quoted(root.name) + ")" + unattached;
      if (first.parent_joint) FailJoint(*first.parent_joint, message);
      FailLink(first.name, message);
    }
    FailLink(name, "is not connected to the root link " + Quoted(root.name) + unattached);
  }
}

std::vector<urdf::JointSharedPtr> Builder::ChildJoints(const urdf::Link& link) const {
  // document order, so the MJCF reads like the URDF (ranks made once: linear in the joints)
  std::vector<urdf::JointSharedPtr> joints = link.child_joints;
  if (joints.size() < 2) return joints;
  auto rank = [&](const urdf::JointSharedPtr& j) {
    auto it = joint_rank_.find(j->name);
    return it == joint_rank_.end() ? joint_rank_.size() : it->second;
  };
  std::stable_sort(joints.begin(), joints.end(),
                   [&](const urdf::JointSharedPtr& a, const urdf::JointSharedPtr& b) {
                     return rank(a) < rank(b);
                   });
  return joints;
}

bool Builder::IsFrameLink(const urdf::Link& link) const {
  return !link.inertial && link.visual_array.empty() && link.collision_array.empty() &&
         link.child_joints.empty();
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
  for (size_t i = 0; i < urdf_.lines.joint_order.size(); ++i) {
    joint_rank_.emplace(urdf_.lines.joint_order[i], i);
  }
  // a tree first: everything below walks it
  if (model_.getRoot()) CheckTree(*model_.getRoot());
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
  if (options_.grip.enabled) AddGripContacts();
  AddNumerics();
  if (options_.exclude_adjacent_contacts) AddExcludes();
  CheckUniqueNames();
  SizeBuffers();
  return out_;
}

}  // namespace builder

MjcfModel BuildMjcfModel(const ParsedUrdf& urdf, const ConvertOptions& options,
                         std::vector<std::string>* warnings) {
  return builder::Builder(urdf, options, warnings).Build();
}

}  // namespace armenv::convert
