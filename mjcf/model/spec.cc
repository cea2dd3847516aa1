#include "mjcf/model/spec.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "base/io/input_file.h"
#include "base/io/text_io.h"
#include "base/io/yaml_input.h"

namespace armenv::model {

SpecError::SpecError(const std::string& file, int line, int column, const std::string& field,
                     const std::string& message)
    : std::runtime_error(file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " +
                         (field.empty() ? "" : field + ": ") + message),
      file_(file),
      line_(line),
      column_(column),
      field_(field),
      message_(message) {}

Eigen::Matrix3d RotationFromRpy(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d RpyFromRotation(const Eigen::Matrix3d& r) {
  // R = Rz(y) Ry(p) Rx(r): r20 = -sin p, r21 = cos p sin r, r22 = cos p cos r
  const double pitch = std::atan2(-r(2, 0), std::hypot(r(0, 0), r(1, 0)));
  double roll, yaw;
  if (std::hypot(r(0, 0), r(1, 0)) < 1e-12) {
    // gimbal lock: put everything into yaw
    roll = 0;
    yaw = std::atan2(-r(0, 1), r(1, 1));
  } else {
    roll = std::atan2(r(2, 1), r(2, 2));
    yaw = std::atan2(r(1, 0), r(0, 0));
  }
  // avoid "-0" noise in generated text
  auto clean = [](double v) { return std::abs(v) < 1e-15 ? 0.0 : v; };
  return Eigen::Vector3d(clean(roll), clean(pitch), clean(yaw));
}

namespace {

constexpr double kPi = 3.14159265358979323846;

// the reader: walks the YAML tree with the current field path, and throws SpecError with the
// line of the node at fault (yaml-cpp marks are 0-based).
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const YAML::Node& at, const std::string& field,
                         const std::string& message) const {
    int line = 0, column = 0;
    if (at.IsDefined()) {
      line = at.Mark().line + 1;
      column = at.Mark().column + 1;
    }
    throw SpecError(file_, line, column, field, message);
  }

  // (map node, allowed keys) => throws on a non-map node, unknown or duplicate keys
  void CheckKeys(const YAML::Node& node, const std::string& field,
                 const std::set<std::string>& allowed) const {
    if (!node.IsMap()) Fail(node, field, "expected a mapping");
    std::set<std::string> seen;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.as<std::string>();
      const std::string where = field.empty() ? key : field + "." + key;
      if (!allowed.count(key)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Fail(it->first, where, "unknown key '" + key + "' (allowed: " + list + ")");
      }
      if (!seen.insert(key).second) Fail(it->first, where, "duplicate key '" + key + "'");
    }
  }

  // (map, key) => the value node, or throws "missing field" at the map's line
  YAML::Node Require(const YAML::Node& map, const std::string& key,
                     const std::string& field) const {
    YAML::Node v = map[key];
    if (!v.IsDefined() || v.IsNull()) {
      Fail(map, Join(field, key), "missing required field '" + key + "'");
    }
    return v;
  }

  static std::string Join(const std::string& field, const std::string& key) {
    return field.empty() ? key : field + "." + key;
  }

  std::string String(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) Fail(node, field, "expected a string");
    std::string s = node.Scalar();
    if (s.empty()) Fail(node, field, "must not be empty");
    return s;
  }

  // a finite number: plain decimal, or "pi" forms ("pi", "-pi/2", "0.5*pi", "3*pi/4")
  double Number(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) Fail(node, field, "expected a number");
    const std::string text = node.Scalar();
    double value = 0;
    if (!ParseNumberText(text, &value)) {
      Fail(node, field, "expected a number, got '" + text + "'");
    }
    if (!std::isfinite(value)) {
      Fail(node, field, "must be a finite number, got '" + text + "'");
    }
    return value;
  }

  double Positive(const YAML::Node& node, const std::string& field) const {
    double v = Number(node, field);
    if (!(v > 0)) Fail(node, field, "must be > 0, got " + FormatDouble(v));
    return v;
  }

  double NonNegative(const YAML::Node& node, const std::string& field) const {
    double v = Number(node, field);
    if (v < 0) Fail(node, field, "must be >= 0, got " + FormatDouble(v));
    return v;
  }

  // (sequence of exactly n numbers) => values
  std::vector<double> Numbers(const YAML::Node& node, const std::string& field, size_t n) const {
    if (!node.IsSequence())
      Fail(node, field, "expected a list of " + std::to_string(n) + " numbers");
    if (node.size() != n) {
      Fail(node, field,
           "expected " + std::to_string(n) + " numbers, got " + std::to_string(node.size()));
    }
    std::vector<double> out;
    for (size_t i = 0; i < n; ++i) {
      out.push_back(Number(node[i], field + "[" + std::to_string(i) + "]"));
    }
    return out;
  }

  Eigen::Vector3d Vector3(const YAML::Node& node, const std::string& field) const {
    auto v = Numbers(node, field, 3);
    return Eigen::Vector3d(v[0], v[1], v[2]);
  }

  // ({ixx, iyy, izz, ixy, ixz, iyz} node, its field) => the symmetric inertia tensor; the
  // diagonal is required, the products default to 0
  Eigen::Matrix3d Inertia(const YAML::Node& node, const std::string& field) const {
    CheckKeys(node, field, {"ixx", "iyy", "izz", "ixy", "ixz", "iyz"});
    auto get = [&](const char* key, bool required) {
      if (!required && !node[key].IsDefined()) return 0.0;
      return Number(Require(node, key, field), field + "." + key);
    };
    const double ixx = get("ixx", true), iyy = get("iyy", true), izz = get("izz", true);
    const double ixy = get("ixy", false), ixz = get("ixz", false), iyz = get("iyz", false);
    Eigen::Matrix3d i;
    i << ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz;
    return i;
  }

  const std::string& file() const { return file_; }

 private:
  // (text) => value of a number or a pi expression; YAML's .inf/.nan spellings are numbers too
  static bool ParseNumberText(std::string text, double* value) {
    std::string t;
    for (char c : text)
      if (c != ' ') t += c;
    if (t == ".inf" || t == ".Inf" || t == "+.inf") return *value = INFINITY, true;
    if (t == "-.inf" || t == "-.Inf") return *value = -INFINITY, true;
    if (t == ".nan" || t == ".NaN") return *value = NAN, true;
    if (ParseDouble(t, value)) return true;
    // [sign][factor*]pi[/divisor]
    const size_t p = t.find("pi");
    if (p == std::string::npos) return false;
    std::string head = t.substr(0, p), tail = t.substr(p + 2);
    double sign = 1, factor = 1, divisor = 1;
    if (!head.empty() && (head[0] == '-' || head[0] == '+')) {
      sign = head[0] == '-' ? -1 : 1;
      head = head.substr(1);
    }
    if (!head.empty()) {
      if (head.back() != '*') return false;
      head.pop_back();
      if (!ParseDouble(head, &factor) || head.find_first_of("+-") != std::string::npos) {
        return false;
      }
    }
    if (!tail.empty()) {
      if (tail[0] != '/') return false;
      if (!ParseDouble(tail.substr(1), &divisor) || divisor == 0) return false;
    }
    *value = sign * factor * kPi / divisor;
    return true;
  }

  std::string file_;
};

JointSpec ParseJoint(const Reader& r, const YAML::Node& node, const std::string& field) {
  r.CheckKeys(node, field, {"name", "type", "dh", "limits", "dynamics"});
  JointSpec j;
  j.line = node.Mark().line + 1;
  j.name = r.String(r.Require(node, "name", field), field + ".name");

  // type
  const YAML::Node type = r.Require(node, "type", field);
  const std::string t = r.String(type, field + ".type");
  if (t == "revolute") {
    j.type = JointType::kRevolute;
  } else if (t == "continuous") {
    j.type = JointType::kContinuous;
  } else if (t == "prismatic") {
    j.type = JointType::kPrismatic;
  } else {
    r.Fail(type, field + ".type",
           "unknown joint type '" + t + "' (expected revolute, continuous or prismatic)");
  }

  // DH parameters: all four required, so a missing one is never silently zero
  const std::string f_dh = field + ".dh";
  const YAML::Node dh = r.Require(node, "dh", field);
  r.CheckKeys(dh, f_dh, {"a", "alpha", "d", "theta_offset"});
  j.dh.a = r.Number(r.Require(dh, "a", f_dh), f_dh + ".a");
  j.dh.alpha = r.Number(r.Require(dh, "alpha", f_dh), f_dh + ".alpha");
  j.dh.d = r.Number(r.Require(dh, "d", f_dh), f_dh + ".d");
  j.dh.theta_offset = r.Number(r.Require(dh, "theta_offset", f_dh), f_dh + ".theta_offset");
  j.dh.prismatic = j.type == JointType::kPrismatic;

  // limits
  const std::string f_lim = field + ".limits";
  const YAML::Node lim = r.Require(node, "limits", field);
  if (j.type == JointType::kContinuous) {
    r.CheckKeys(lim, f_lim, {"velocity", "effort"});
  } else {
    r.CheckKeys(lim, f_lim, {"lower", "upper", "velocity", "effort"});
    const YAML::Node lower = r.Require(lim, "lower", f_lim);
    j.lower = r.Number(lower, f_lim + ".lower");
    j.upper = r.Number(r.Require(lim, "upper", f_lim), f_lim + ".upper");
    if (!(j.lower < j.upper)) {
      r.Fail(
          lower, f_lim + ".lower",
          "lower (" + FormatDouble(j.lower) + ") must be < upper (" + FormatDouble(j.upper) + ")");
    }
  }
  j.velocity = r.Positive(r.Require(lim, "velocity", f_lim), f_lim + ".velocity");
  j.effort = r.Positive(r.Require(lim, "effort", f_lim), f_lim + ".effort");

  // dynamics (optional, default 0)
  if (YAML::Node dyn = node["dynamics"]; dyn.IsDefined()) {
    const std::string f_dyn = field + ".dynamics";
    r.CheckKeys(dyn, f_dyn, {"damping", "friction", "armature"});
    if (dyn["armature"].IsDefined()) {
      j.armature = r.NonNegative(dyn["armature"], f_dyn + ".armature");
    }
    if (dyn["damping"].IsDefined()) j.damping = r.NonNegative(dyn["damping"], f_dyn + ".damping");
    if (dyn["friction"].IsDefined()) {
      j.friction = r.NonNegative(dyn["friction"], f_dyn + ".friction");
    }
  }
  return j;
}

ShapeSpec ParseShape(const Reader& r, const YAML::Node& node, const std::string& field) {
  if (!node.IsMap()) r.Fail(node, field, "expected a mapping");
  ShapeSpec s;
  s.line = node.Mark().line + 1;

  // which shape: exactly one of the shape keys; anything else is an unknown shape
  static const std::set<std::string> kShapes = {"cylinder", "box", "sphere", "inertial"};
  static const std::set<std::string> kOther = {"origin", "density", "mass"};
  std::string kind;
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    if (kShapes.count(key)) {
      if (!kind.empty()) {
        r.Fail(it->first, field + "." + key,
               "a shape has exactly one of cylinder, box, sphere, inertial (found " + kind +
                   " and " + key + ")");
      }
      kind = key;
    } else if (!kOther.count(key)) {
      r.Fail(it->first, field + "." + key,
             "unknown shape or key '" + key +
                 "' (shapes: cylinder, box, sphere, inertial; keys: origin, density, mass)");
    }
  }
  if (kind.empty()) {
    r.Fail(node, field, "missing the shape (one of cylinder, box, sphere, inertial)");
  }
  const std::string f_kind = field + "." + kind;
  const YAML::Node g = node[kind];

  // geometry
  if (kind == "cylinder") {
    s.kind = ShapeKind::kCylinder;
    r.CheckKeys(g, f_kind, {"radius", "height", "axis"});
    s.radius = r.Positive(r.Require(g, "radius", f_kind), f_kind + ".radius");
    s.height = r.Positive(r.Require(g, "height", f_kind), f_kind + ".height");
    const YAML::Node axis = r.Require(g, "axis", f_kind);
    const std::string a = r.String(axis, f_kind + ".axis");
    if (a == "x") {
      s.axis = Axis::kX;
    } else if (a == "y") {
      s.axis = Axis::kY;
    } else if (a == "z") {
      s.axis = Axis::kZ;
    } else {
      r.Fail(axis, f_kind + ".axis", "expected x, y or z, got '" + a + "'");
    }
  } else if (kind == "box") {
    s.kind = ShapeKind::kBox;
    r.CheckKeys(g, f_kind, {"size"});
    const YAML::Node size = r.Require(g, "size", f_kind);
    s.size = r.Vector3(size, f_kind + ".size");
    for (int i = 0; i < 3; ++i) {
      if (!(s.size(i) > 0)) {
        r.Fail(size[i], f_kind + ".size[" + std::to_string(i) + "]",
               "must be > 0, got " + FormatDouble(s.size(i)));
      }
    }
  } else if (kind == "sphere") {
    s.kind = ShapeKind::kSphere;
    r.CheckKeys(g, f_kind, {"radius"});
    s.radius = r.Positive(r.Require(g, "radius", f_kind), f_kind + ".radius");
  } else {
    s.kind = ShapeKind::kInertial;
    r.CheckKeys(g, f_kind, {"mass", "com", "inertia"});
    s.mass = r.Positive(r.Require(g, "mass", f_kind), f_kind + ".mass");
    if (g["com"].IsDefined()) s.com = r.Vector3(g["com"], f_kind + ".com");
    const std::string f_in = f_kind + ".inertia";
    const YAML::Node in = r.Require(g, "inertia", f_kind);
    s.inertia = r.Inertia(in, f_in);
    MassProperties mp;
    mp.mass = *s.mass;
    mp.inertia = s.inertia;
    if (std::string err = CheckMassProperties(mp); !err.empty()) r.Fail(in, f_in, err);
    if (node["density"].IsDefined()) {
      r.Fail(node["density"], field + ".density", "an explicit inertial takes no density");
    }
    if (node["mass"].IsDefined()) {
      r.Fail(node["mass"], field + ".mass", "an explicit inertial gives its mass inside");
    }
  }

  // density or mass (primitives): exactly one
  if (s.kind != ShapeKind::kInertial) {
    const bool has_density = node["density"].IsDefined(), has_mass = node["mass"].IsDefined();
    if (has_density == has_mass) {
      r.Fail(node, field,
             has_density ? "give a density or a mass, not both" : "missing 'density' or 'mass'");
    }
    if (has_density) s.density = r.Positive(node["density"], field + ".density");
    if (has_mass) s.mass = r.Positive(node["mass"], field + ".mass");
  }

  // placement in the link frame
  if (YAML::Node o = node["origin"]; o.IsDefined()) {
    const std::string f_o = field + ".origin";
    r.CheckKeys(o, f_o, {"xyz", "rpy"});
    if (o["xyz"].IsDefined()) s.xyz = r.Vector3(o["xyz"], f_o + ".xyz");
    if (o["rpy"].IsDefined()) s.rpy = r.Vector3(o["rpy"], f_o + ".rpy");
  }
  s.pose = Eigen::Isometry3d::Identity();
  s.pose.translation() = s.xyz;
  s.pose.linear() = RotationFromRpy(s.rpy);
  return s;
}

ReferenceRow ParseReference(const Reader& r, const YAML::Node& node, const std::string& field) {
  r.CheckKeys(node, field, {"source", "mass", "inertia_diagonal", "about", "decimals"});
  ReferenceRow ref;
  ref.line = node.Mark().line + 1;
  ref.source = r.String(r.Require(node, "source", field), field + ".source");
  if (node["mass"].IsDefined()) ref.mass = r.Positive(node["mass"], field + ".mass");
  if (node["inertia_diagonal"].IsDefined()) {
    ref.principal = r.Vector3(node["inertia_diagonal"], field + ".inertia_diagonal");
  }
  const YAML::Node about = r.Require(node, "about", field);
  const std::string a = r.String(about, field + ".about");
  if (a == "com") {
    ref.about = ReferenceRow::About::kCom;
  } else if (a == "link_origin") {
    ref.about = ReferenceRow::About::kLinkOrigin;
  } else {
    r.Fail(about, field + ".about", "expected com or link_origin, got '" + a + "'");
  }
  if (node["decimals"].IsDefined()) {
    const double d = r.Number(node["decimals"], field + ".decimals");
    if (d != std::floor(d) || d < 0 || d > 12) {
      r.Fail(node["decimals"], field + ".decimals", "expected an integer in [0, 12]");
    }
    ref.decimals = static_cast<int>(d);
  }
  return ref;
}

LinkSpec ParseLink(const Reader& r, const YAML::Node& node, const std::string& field) {
  r.CheckKeys(node, field, {"name", "color", "shapes", "reference", "inertial"});
  LinkSpec l;
  l.line = node.Mark().line + 1;
  l.name = r.String(r.Require(node, "name", field), field + ".name");
  if (YAML::Node c = node["color"]; c.IsDefined()) {
    auto v = r.Numbers(c, field + ".color", 4);
    for (int i = 0; i < 4; ++i) {
      if (v[i] < 0 || v[i] > 1) {
        r.Fail(c[i], field + ".color[" + std::to_string(i) + "]",
               "colour components are in [0, 1], got " + FormatDouble(v[i]));
      }
    }
    l.rgba = Eigen::Vector4d(v[0], v[1], v[2], v[3]);
  }
  const YAML::Node shapes = r.Require(node, "shapes", field);
  if (!shapes.IsSequence() || shapes.size() == 0) {
    r.Fail(shapes, field + ".shapes", "expected a non-empty list of shapes");
  }
  for (size_t i = 0; i < shapes.size(); ++i) {
    l.shapes.push_back(ParseShape(r, shapes[i], field + ".shapes[" + std::to_string(i) + "]"));
  }
  if (YAML::Node ref = node["reference"]; ref.IsDefined()) {
    l.reference = ParseReference(r, ref, field + ".reference");
  }
  // explicit link inertial: {mass, com, inertia: {ixx, iyy, izz, ixy, ixz, iyz}}, DH frame
  if (YAML::Node in = node["inertial"]; in.IsDefined()) {
    const std::string f_in = field + ".inertial";
    r.CheckKeys(in, f_in, {"mass", "com", "inertia"});
    MassProperties mp;
    mp.mass = r.Positive(r.Require(in, "mass", f_in), f_in + ".mass");
    if (in["com"].IsDefined()) mp.com = r.Vector3(in["com"], f_in + ".com");
    const std::string f_t = f_in + ".inertia";
    const YAML::Node t = r.Require(in, "inertia", f_in);
    mp.inertia = r.Inertia(t, f_t);
    if (std::string err = CheckMassProperties(mp); !err.empty()) r.Fail(t, f_t, err);
    l.inertial = mp;
  }
  return l;
}

// (a box's `{size: [x, y, z]}`) => its edges, each > 0
Eigen::Vector3d ParseBoxSize(const Reader& r, const YAML::Node& node, const std::string& field) {
  r.CheckKeys(node, field, {"size"});
  const YAML::Node size = r.Require(node, "size", field);
  const Eigen::Vector3d v = r.Vector3(size, field + ".size");
  for (int i = 0; i < 3; ++i) {
    if (!(v(i) > 0)) {
      r.Fail(size[i], field + ".size[" + std::to_string(i) + "]",
             "must be > 0, got " + FormatDouble(v(i)));
    }
  }
  return v;
}

// (end_effector map, names already taken by links, joints and the tool) => the gripper
GripperSpec ParseGripper(const Reader& r, const YAML::Node& node, const std::string& field,
                         const std::set<std::string>& names) {
  r.CheckKeys(node, field,
              {"type", "name", "stroke", "closed_gap", "finger", "pad", "density", "limits",
               "dynamics", "color"});
  GripperSpec g;
  g.line = node.Mark().line + 1;
  const YAML::Node type = r.Require(node, "type", field);
  if (const std::string t = r.String(type, field + ".type"); t != "parallel_jaw") {
    r.Fail(type, field + ".type", "unknown end effector type '" + t + "' (expected parallel_jaw)");
  }
  if (node["name"].IsDefined()) g.name = r.String(node["name"], field + ".name");
  const YAML::Node stroke = r.Require(node, "stroke", field);
  g.stroke = r.Positive(stroke, field + ".stroke");
  if (node["closed_gap"].IsDefined()) {
    g.closed_gap = r.NonNegative(node["closed_gap"], field + ".closed_gap");
  }
  g.finger = ParseBoxSize(r, r.Require(node, "finger", field), field + ".finger");
  const YAML::Node pad = r.Require(node, "pad", field);
  g.pad = ParseBoxSize(r, pad, field + ".pad");
  g.density = r.Positive(r.Require(node, "density", field), field + ".density");

  // limits of the finger joints: effort is the grip force limit
  const std::string f_lim = field + ".limits";
  const YAML::Node lim = r.Require(node, "limits", field);
  r.CheckKeys(lim, f_lim, {"velocity", "effort"});
  g.velocity = r.Positive(r.Require(lim, "velocity", f_lim), f_lim + ".velocity");
  g.effort = r.Positive(r.Require(lim, "effort", f_lim), f_lim + ".effort");
  if (YAML::Node dyn = node["dynamics"]; dyn.IsDefined()) {
    r.CheckKeys(dyn, field + ".dynamics", {"damping"});
    if (dyn["damping"].IsDefined()) {
      g.damping = r.NonNegative(dyn["damping"], field + ".dynamics.damping");
    }
  }
  if (YAML::Node c = node["color"]; c.IsDefined()) {
    auto v = r.Numbers(c, field + ".color", 4);
    for (int i = 0; i < 4; ++i) {
      if (v[i] < 0 || v[i] > 1) {
        r.Fail(c[i], field + ".color[" + std::to_string(i) + "]",
               "colour components are in [0, 1], got " + FormatDouble(v[i]));
      }
    }
    g.rgba = Eigen::Vector4d(v[0], v[1], v[2], v[3]);
  }

  // geometry that cannot be built: a pad off its finger, a jaw wider than the gap it opens to
  const char* axes = "xyz";
  for (int i : {0, 2}) {
    if (g.pad(i) > g.finger(i)) {
      r.Fail(pad, field + ".pad.size[" + std::to_string(i) + "]",
             std::string("the pad is larger than its finger along ") + axes[i] + " (" +
                 FormatDouble(g.pad(i)) + " > " + FormatDouble(g.finger(i)) + " m)");
    }
  }
  if (g.closed_gap >= g.stroke) {
    r.Fail(node["closed_gap"], field + ".closed_gap",
           "the closed gripper (gap " + FormatDouble(g.closed_gap) +
               " m between the pads) is as wide as or wider than its stroke " +
               FormatDouble(g.stroke) + " m: the fingers would not move");
  }

  // its link and joint names must be new
  for (const std::string& n : {g.left_joint(), g.right_joint(), g.left_link(), g.right_link()}) {
    if (names.count(n)) {
      r.Fail(node["name"].IsDefined() ? node["name"] : node, field + ".name",
             "the gripper's link or joint name '" + n + "' is already taken");
    }
  }
  return g;
}

RobotSpec ParseRoot(const Reader& r, const YAML::Node& root) {
  if (!root.IsDefined() || root.IsNull()) r.Fail(root, "", "the spec is empty");
  r.CheckKeys(root, "", {"name", "joints", "links", "tool", "gravity", "end_effector"});
  RobotSpec spec;
  spec.file = r.file();
  spec.name = r.String(r.Require(root, "name", ""), "name");
  if (root["gravity"].IsDefined()) spec.gravity = r.Vector3(root["gravity"], "gravity");

  // joints and links
  const YAML::Node joints = r.Require(root, "joints", "");
  if (!joints.IsSequence() || joints.size() == 0) {
    r.Fail(joints, "joints", "expected a non-empty list of joints");
  }
  for (size_t i = 0; i < joints.size(); ++i) {
    spec.joints.push_back(ParseJoint(r, joints[i], "joints[" + std::to_string(i) + "]"));
  }
  const YAML::Node links = r.Require(root, "links", "");
  if (!links.IsSequence()) r.Fail(links, "links", "expected a list of links");
  for (size_t i = 0; i < links.size(); ++i) {
    spec.links.push_back(ParseLink(r, links[i], "links[" + std::to_string(i) + "]"));
  }
  if (spec.links.size() != spec.joints.size() + 1) {
    r.Fail(links, "links",
           "a serial arm with " + std::to_string(spec.joints.size()) + " joints has " +
               std::to_string(spec.joints.size() + 1) + " links (base first), got " +
               std::to_string(spec.links.size()));
  }

  // unique names (URDF needs them unique across links and joints)
  std::set<std::string> names;
  for (size_t i = 0; i < spec.joints.size(); ++i) {
    if (!names.insert(spec.joints[i].name).second) {
      r.Fail(joints[i]["name"], "joints[" + std::to_string(i) + "].name",
             "duplicate name '" + spec.joints[i].name + "'");
    }
  }
  for (size_t i = 0; i < spec.links.size(); ++i) {
    if (!names.insert(spec.links[i].name).second) {
      r.Fail(links[i]["name"], "links[" + std::to_string(i) + "].name",
             "duplicate name '" + spec.links[i].name + "'");
    }
  }

  // every link's combined mass properties must be physical
  for (size_t i = 0; i < spec.links.size(); ++i) {
    MassProperties mp;
    try {
      mp = LinkMassProperties(spec.links[i]);
    } catch (const std::invalid_argument& e) {
      // extreme sizes overflow or underflow the mass (a 1e200 m radius, a 1e-200 m edge)
      r.Fail(links[i], "links[" + std::to_string(i) + "]",
             "link '" + spec.links[i].name + "': " + e.what());
    }
    if (std::string err = CheckMassProperties(mp); !err.empty()) {
      r.Fail(links[i], "links[" + std::to_string(i) + "]",
             "link '" + spec.links[i].name + "': " + err);
    }
  }

  // tool point
  if (YAML::Node t = root["tool"]; t.IsDefined()) {
    r.CheckKeys(t, "tool", {"name", "link", "xyz"});
    ToolSpec tool;
    tool.line = t.Mark().line + 1;
    if (t["name"].IsDefined()) tool.name = r.String(t["name"], "tool.name");
    const YAML::Node link = r.Require(t, "link", "tool");
    tool.link = r.String(link, "tool.link");
    for (size_t i = 0; i < spec.links.size(); ++i) {
      if (spec.links[i].name == tool.link) tool.link_index = static_cast<int>(i);
    }
    if (tool.link_index < 0) r.Fail(link, "tool.link", "no link named '" + tool.link + "'");
    if (names.count(tool.name)) {
      r.Fail(t, "tool.name", "name '" + tool.name + "' is already a link or joint");
    }
    if (t["xyz"].IsDefined()) tool.xyz = r.Vector3(t["xyz"], "tool.xyz");
    spec.tool = tool;
    names.insert(tool.name);
  }

  // the end effector, mounted on the tool point
  if (YAML::Node ee = root["end_effector"]; ee.IsDefined()) {
    if (!spec.tool) {
      r.Fail(ee, "end_effector", "an end effector mounts on the tool point: give 'tool' too");
    }
    spec.gripper = ParseGripper(r, ee, "end_effector", names);
  }
  return spec;
}

}  // namespace

MassProperties ShapeMassProperties(const ShapeSpec& shape) {
  MassProperties local;
  // a primitive given by its mass gets the density that yields that mass
  auto with_density = [&](auto make) {
    if (shape.density) return make(*shape.density);
    MassProperties unit = make(1.0);
    return make(*shape.mass / unit.mass);
  };
  switch (shape.kind) {
    case ShapeKind::kCylinder:
      local = with_density(
          [&](double rho) { return UniformCylinder(shape.radius, shape.height, shape.axis, rho); });
      break;
    case ShapeKind::kBox:
      local = with_density([&](double rho) { return UniformBox(shape.size, rho); });
      break;
    case ShapeKind::kSphere:
      local = with_density([&](double rho) { return UniformSphere(shape.radius, rho); });
      break;
    case ShapeKind::kInertial:
      local.mass = shape.mass.value_or(0);
      local.com = shape.com;
      local.inertia = shape.inertia;
      break;
  }
  return Transform(shape.pose, local);
}

MassProperties LinkMassProperties(const LinkSpec& link) {
  if (link.inertial) return *link.inertial;
  MassProperties total;
  for (const auto& s : link.shapes) total = Combine(total, ShapeMassProperties(s));
  return total;
}

LinkSpec GripperFingerLink(const RobotSpec& spec, bool left) {
  const GripperSpec& g = *spec.gripper;
  const double side = left ? 1 : -1;
  LinkSpec link;
  link.name = left ? g.left_link() : g.right_link();
  link.rgba = g.rgba;
  link.line = g.line;
  // the finger outside its pad, from the tool point out along the approach
  ShapeSpec finger;
  finger.kind = ShapeKind::kBox;
  finger.size = g.finger;
  finger.density = g.density;
  const double face = g.closed_gap / 2;  // the pad's inner face at q = 0
  finger.xyz = Eigen::Vector3d(0, side * (face + g.pad.y() + g.finger.y() / 2), g.finger.z() / 2);
  // the pad on the finger's inner face, at its tip
  ShapeSpec pad = finger;
  pad.size = g.pad;
  pad.xyz = Eigen::Vector3d(0, side * (face + g.pad.y() / 2), g.finger.z() - g.pad.z() / 2);
  for (ShapeSpec* s : {&finger, &pad}) {
    s->line = g.line;
    s->pose = Eigen::Isometry3d::Identity();
    s->pose.translation() = s->xyz;
    link.shapes.push_back(*s);
  }
  return link;
}

kinematics::DhChain ChainFromSpec(const RobotSpec& spec) {
  kinematics::DhChain chain;
  for (const auto& j : spec.joints) {
    kinematics::DhJoint row = j.dh;
    row.prismatic = j.type == JointType::kPrismatic;
    chain.joints.push_back(row);
  }
  return chain;
}

RobotSpec ParseSpec(const std::string& text, const std::string& file) {
  Reader reader(file);
  YAML::Node root;
  try {
    root = LoadYaml(text, file);
  } catch (const YamlError& e) {
    throw SpecError(file, e.line(), e.column(), "", e.message());
  }
  try {
    return ParseRoot(reader, root);
  } catch (const YAML::Exception& e) {
    // conversion errors inside yaml-cpp (e.g. a non-scalar key)
    throw SpecError(file, e.mark.line + 1, e.mark.column + 1, "", e.msg);
  }
}

RobotSpec LoadSpecFile(const std::string& path) {
  std::string text;
  if (std::string e = ReadInputFile(path, &text, kMaxConfigFileBytes); !e.empty()) {
    throw SpecError(path, 0, 0, "", "cannot read the spec file: " + e);
  }
  return ParseSpec(text, path);
}

}  // namespace armenv::model
