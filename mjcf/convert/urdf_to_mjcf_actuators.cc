// Stage 2 of the converter, the Builder's model-wide parts: actuators and sensors per actuated
// joint, mimic equalities, ros_control gains as custom numerics, adjacent-body contact excludes
// and MuJoCo 2.2's preallocated buffer sizes (urdf_to_mjcf_builder.h).
#include "mjcf/convert/urdf_to_mjcf_builder.h"

namespace armenv::convert::builder {

namespace {
// the mimic equalities' impedance (MJCF solimp d0, dwidth): harder than MuJoCo's (0.9, 0.95),
// so the steady violation under a force, (1 - d)/d of the unconstrained acceleration times the
// time constant squared, is about a fifth of the default's
constexpr double kMimicImpedance0 = 0.98;
constexpr double kMimicImpedanceWidth = 0.99;
}  // namespace

void Builder::AddActuatorsAndSensors() {
  // MJCF joints by name, found once (the last of a name wins, as a scan would)
  std::map<std::string, const Joint*> by_name;
  for (const Body& b : out_.bodies) {
    for (const Joint& candidate : b.joints) by_name[candidate.name] = &candidate;
  }
  for (const urdf::Joint* j : actuated_) {
    for (const std::string& mjcf_joint : mjcf_joints_[j->name]) {
      auto found = by_name.find(mjcf_joint);
      const Joint* joint = found == by_name.end() ? nullptr : found->second;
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
      // a gripper action controller's max_effort limits its joint's effort when it is lower
      double effort = joint->effort;
      if (options_.controllers) {
        const JointPositionControllerConfig* pc = options_.controllers->FindJoint(j->name);
        if (pc && pc->gripper && (!(effort > 0) || pc->max_effort < effort)) {
          effort = pc->max_effort;
        }
      }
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
    q.timeconst = options_.mimic_timeconst == 0 ? 2 * out_.options.timestep
                                                : std::max(0.0, options_.mimic_timeconst);
    if (options_.mimic_timeconst >= 0) {
      q.impedance0 = kMimicImpedance0;
      q.impedance_width = kMimicImpedanceWidth;
    }
    out_.equalities.push_back(q);
  }
}

void Builder::AddGripContacts() {
  // (MJCF joint name) => whether it is a slide joint, and its body
  auto slide_body = [&](const std::string& joint) {
    for (size_t b = 0; b < out_.bodies.size(); ++b) {
      for (const Joint& j : out_.bodies[b].joints) {
        if (j.name == joint) return j.kind == JointKind::kSlide ? static_cast<int>(b) : -1;
      }
    }
    return -1;
  };
  bool gripper = false;
  for (const JointEquality& q : out_.equalities) {
    const int follower = slide_body(q.joint1), leader = slide_body(q.joint2);
    if (follower < 0 || leader < 0) continue;
    gripper = true;
    for (int b : {follower, leader}) {
      for (Geom& g : out_.bodies[b].geoms) {
        if (g.visual) continue;
        g.contact = options_.grip.pads;
        if (g.contact->timeconst == 0) g.contact->timeconst = 2 * out_.options.timestep;
      }
    }
  }
  if (!gripper) return;
  out_.options.cone = options_.grip.cone;
  out_.options.impratio = options_.grip.impratio;
  out_.options.noslip_iterations = options_.grip.noslip_iterations;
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
    out_.excludes.push_back({body1, out_.bodies[child->second].name, ""});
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
  if (sim.nconmax <= 0) {
    sim.nconmax =
        std::min(kMaxAutoContacts, std::max(kMinContacts, kContactsPerGeom * collision_geoms));
  }
  if (sim.njmax <= 0) {
    sim.njmax =
        std::min(kMaxAutoConstraintRows,
                 std::max(kMinConstraintRows, kRowsPerContact * sim.nconmax + 2 * joints +
                                                  6 * static_cast<int>(out_.equalities.size())));
  }
}

}  // namespace armenv::convert::builder
