#include "mjcf/controllers/ros_controllers.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "base/io/input_file.h"
#include "base/io/text_io.h"
#include "base/io/yaml_input.h"

namespace armenv {

namespace {

// (source, yaml mark) => "SOURCE:LINE: " (yaml-cpp lines are 0-based)
std::string Where(const std::string& source, const YAML::Mark& mark) {
  return source + ":" + std::to_string(mark.line + 1) + ": ";
}

[[noreturn]] void Fail(const std::string& source, const YAML::Node& node,
                       const std::string& message) {
  throw ControllersError(Where(source, node.Mark()) + message);
}

// (scalar node) => finite number, or ControllersError naming `what`
double ReadNumber(const std::string& source, const YAML::Node& node, const std::string& what) {
  if (!node.IsScalar()) Fail(source, node, what + " must be a number");
  double value = 0;
  if (!ParseDouble(node.Scalar(), &value) || !std::isfinite(value)) {
    Fail(source, node, what + " must be a finite number, got '" + node.Scalar() + "'");
  }
  return value;
}

bool ReadBool(const std::string& source, const YAML::Node& node, const std::string& what) {
  if (node.IsScalar()) {
    const std::string& s = node.Scalar();
    if (s == "true" || s == "True" || s == "TRUE" || s == "1") return true;
    if (s == "false" || s == "False" || s == "FALSE" || s == "0") return false;
  }
  Fail(source, node, what + " must be true or false");
}

std::string ReadString(const std::string& source, const YAML::Node& node, const std::string& what) {
  if (!node.IsScalar() || node.Scalar().empty()) Fail(source, node, what + " must be a name");
  return node.Scalar();
}

// (pid map) => gains with control_toolbox::Pid::init's defaults and sign rules
PidGains ReadPid(const std::string& source, const std::string& controller, const YAML::Node& pid,
                 std::vector<std::string>* warnings) {
  if (!pid.IsMap())
    Fail(source, pid, controller + ": 'pid' must be a map {p: ..., i: ..., d: ...}");
  PidGains g;
  bool has_p = false, has_clamp = false, has_min = false, has_max = false;
  double clamp = 0, clamp_min = 0, clamp_max = 0;
  for (auto it = pid.begin(); it != pid.end(); ++it) {
    const std::string key = it->first.Scalar();
    const YAML::Node value = it->second;
    const std::string what = controller + ": pid." + key;
    if (key == "p") {
      g.p = ReadNumber(source, value, what);
      has_p = true;
    } else if (key == "i") {
      g.i = ReadNumber(source, value, what);
    } else if (key == "d") {
      g.d = ReadNumber(source, value, what);
    } else if (key == "i_clamp") {
      clamp = ReadNumber(source, value, what);
      has_clamp = true;
    } else if (key == "i_clamp_min") {
      clamp_min = ReadNumber(source, value, what);
      has_min = true;
    } else if (key == "i_clamp_max") {
      clamp_max = ReadNumber(source, value, what);
      has_max = true;
    } else if (key == "antiwindup") {
      g.antiwindup = ReadBool(source, value, what);
    } else if (key == "publish_state") {
      (void)ReadBool(source, value, what);  // a ROS topic option; nothing to simulate
    } else {
      warnings->push_back(Where(source, it->first.Mark()) + controller + ": unknown pid key '" +
                          key + "' ignored (known: p, i, d, i_clamp, i_clamp_min, i_clamp_max, " +
                          "antiwindup)");
    }
  }
  if (!has_p) Fail(source, pid, controller + ": missing gain 'p' in pid (p is required)");
  // control_toolbox: i_clamp gives both sides; the explicit sides override, signs forced
  g.i_clamp_max = std::abs(clamp);
  g.i_clamp_min = -std::abs(clamp);
  if (has_min) g.i_clamp_min = -std::abs(clamp_min);
  if (has_max) g.i_clamp_max = std::abs(clamp_max);
  g.has_i_clamp = has_clamp || has_min || has_max;
  if (g.i != 0 && g.i_clamp_min == 0 && g.i_clamp_max == 0) {
    warnings->push_back(Where(source, pid.Mark()) + controller + ": i = " + FormatDouble(g.i) +
                        " but the integral clamp is 0 (no i_clamp given): under control_toolbox " +
                        "rules the integral term stays 0 and this controller runs as PD");
  }
  return g;
}

// (gripper action controller's name, its map) => its config (ROS 1 gripper_action_controller
// with the effort interface: gains under gains/JOINT, the PID's effort clamped to max_effort)
JointPositionControllerConfig ReadGripper(const std::string& source, const std::string& name,
                                          const YAML::Node& key, const YAML::Node& body,
                                          ControllersConfig* config) {
  JointPositionControllerConfig c;
  c.name = name;
  c.line = key.Mark().line + 1;
  c.gripper = true;
  if (!body["joint"]) Fail(source, key, name + ": missing 'joint'");
  c.joint = ReadString(source, body["joint"], name + ": joint");
  const YAML::Node gains = body["gains"];
  if (!gains || !gains.IsMap() || !gains[c.joint]) {
    Fail(source, gains ? gains : key,
         name + ": missing gains ('gains: {" + c.joint + ": {p: ..., i: ..., d: ...}}')");
  }
  for (auto it = gains.begin(); it != gains.end(); ++it) {
    if (it->first.Scalar() != c.joint) {
      Fail(source, it->first,
           name + ": gains for joint '" + it->first.Scalar() +
               "', but the controller's joint is '" + c.joint + "'");
    }
  }
  c.pid = ReadPid(source, name, gains[c.joint], &config->warnings);
  // parameters: max_effort required (ROS's 0 would mean no limit), the others ROS's defaults
  if (!body["max_effort"]) Fail(source, key, name + ": missing 'max_effort' (N, > 0)");
  for (auto it = body.begin(); it != body.end(); ++it) {
    const std::string k = it->first.Scalar();
    const std::string what = name + ": " + k;
    double* target = k == "max_effort"                 ? &c.max_effort
                     : k == "goal_tolerance"           ? &c.goal_tolerance
                     : k == "stall_velocity_threshold" ? &c.stall_velocity_threshold
                     : k == "stall_timeout"            ? &c.stall_timeout
                                                       : nullptr;
    if (target) {
      *target = ReadNumber(source, it->second, what);
      if (!(*target > 0)) Fail(source, it->second, what + " must be > 0");
    } else if (k == "action_monitor_rate") {
      if (!(ReadNumber(source, it->second, what) > 0)) {
        Fail(source, it->second, what + " must be > 0");
      }
    } else if (k != "type" && k != "joint" && k != "gains") {
      config->warnings.push_back(Where(source, it->first.Mark()) + name + ": unknown key '" + k +
                                 "' ignored (known: joint, gains, max_effort, goal_tolerance, " +
                                 "stall_velocity_threshold, stall_timeout, action_monitor_rate)");
    }
  }
  for (const auto& other : config->position_controllers) {
    if (other.joint == c.joint) {
      Fail(source, key,
           name + ": joint '" + c.joint + "' is already driven by '" + other.name + "' (line " +
               std::to_string(other.line) + ")");
    }
  }
  return c;
}

// (controller name, its map) => appended to config
void ReadController(const std::string& source, const std::string& name, const YAML::Node& key,
                    const YAML::Node& body, ControllersConfig* config) {
  const std::string type = ReadString(source, body["type"], name + ": type");
  const int line = key.Mark().line + 1;
  if (type == kJointStateControllerType) {
    JointStateControllerConfig c;
    c.name = name;
    c.line = line;
    if (!body["publish_rate"]) Fail(source, key, name + ": missing 'publish_rate'");
    c.publish_rate = ReadNumber(source, body["publish_rate"], name + ": publish_rate");
    if (c.publish_rate <= 0)
      Fail(source, body["publish_rate"], name + ": publish_rate must be > 0");
    config->joint_state_controllers.push_back(c);
  } else if (type == kJointPositionControllerType) {
    JointPositionControllerConfig c;
    c.name = name;
    c.line = line;
    if (!body["joint"]) Fail(source, key, name + ": missing 'joint'");
    c.joint = ReadString(source, body["joint"], name + ": joint");
    if (!body["pid"]) Fail(source, key, name + ": missing gains ('pid: {p: ..., i: ..., d: ...}')");
    c.pid = ReadPid(source, name, body["pid"], &config->warnings);
    for (const auto& other : config->position_controllers) {
      if (other.joint == c.joint) {
        Fail(source, key,
             name + ": joint '" + c.joint + "' is already driven by '" + other.name + "' (line " +
                 std::to_string(other.line) + ")");
      }
    }
    config->position_controllers.push_back(c);
  } else if (type == kGripperActionControllerType) {
    config->position_controllers.push_back(ReadGripper(source, name, key, body, config));
  } else {
    Fail(source, body["type"],
         name + ": unknown controller type '" + type +
             "' (supported: " + kJointStateControllerType + ", " + kJointPositionControllerType +
             ", " + kGripperActionControllerType + ")");
  }
}

// (map of controllers or namespaces) => controllers appended, recursing into namespaces
void ReadMap(const std::string& source, const YAML::Node& map, int depth,
             ControllersConfig* config) {
  std::set<std::string> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    const YAML::Node key = it->first;
    const YAML::Node body = it->second;
    const std::string name = key.IsScalar() ? key.Scalar() : std::string();
    if (name.empty()) Fail(source, key, "controller names must be plain strings");
    if (!seen.insert(name).second) Fail(source, key, "duplicate key '" + name + "'");
    if (!body.IsMap()) Fail(source, key, name + ": expected a controller (a map with 'type')");
    if (body["type"]) {
      ReadController(source, name, key, body, config);
    } else if (depth < 4) {
      // a namespace: every value below must itself be a controller or namespace
      ReadMap(source, body, depth + 1, config);
    } else {
      Fail(source, key, name + ": no 'type' (not a controller)");
    }
  }
}

// (name) => the name as a YAML scalar, double-quoted when it is not a plain identifier
std::string YamlName(const std::string& name) {
  bool plain = !name.empty();
  for (char c : name) {
    plain &= (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
             c == '_' || c == '-' || c == '.' || c == '/';
  }
  if (plain && name.front() != '-') return name;
  std::string out = "\"";
  for (char c : name) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

}  // namespace

const JointPositionControllerConfig* ControllersConfig::FindJoint(const std::string& joint) const {
  for (const auto& c : position_controllers) {
    if (c.joint == joint) return &c;
  }
  return nullptr;
}

ControllersConfig ParseControllersYaml(const std::string& text, const std::string& source) {
  ControllersConfig config;
  config.source = source;
  YAML::Node root;
  try {
    root = LoadYaml(text, source);
  } catch (const YamlError& e) {
    throw ControllersError(e.what());
  }
  if (!root || root.IsNull()) throw ControllersError(source + ":1: empty controllers file");
  if (!root.IsMap()) Fail(source, root, "expected a map of controllers at the top level");
  try {
    ReadMap(source, root, 0, &config);
  } catch (const YAML::Exception& e) {
    // yaml-cpp conversion errors (should not happen: we read scalars as text)
    throw ControllersError(Where(source, e.mark) + e.msg);
  }
  if (config.joint_state_controllers.empty() && config.position_controllers.empty()) {
    throw ControllersError(source + ":1: no controllers found");
  }
  return config;
}

ControllersConfig LoadControllersFile(const std::string& path) {
  std::string text;
  if (std::string e = ReadInputFile(path, &text, kMaxConfigFileBytes); !e.empty()) {
    throw ControllersError(path + ": cannot read the controllers file: " + e);
  }
  return ParseControllersYaml(text, path);
}

void CheckControllerJoints(const ControllersConfig& config,
                           const std::vector<std::string>& model_joints) {
  for (const auto& c : config.position_controllers) {
    bool found = false;
    for (const auto& j : model_joints) found |= j == c.joint;
    if (!found) {
      std::string known;
      for (const auto& j : model_joints) known += (known.empty() ? "" : ", ") + j;
      throw ControllersError(config.source + ":" + std::to_string(c.line) + ": " + c.name +
                             ": unknown joint '" + c.joint + "' (the model has: " + known + ")");
    }
  }
}

std::string WriteControllersYaml(const ControllersConfig& config, const std::string& header) {
  std::string out;
  // header comment lines
  if (!header.empty()) {
    std::istringstream lines(header);
    std::string line;
    while (std::getline(lines, line)) out += line.empty() ? "#\n" : "# " + line + "\n";
  }
  for (const auto& c : config.joint_state_controllers) {
    out += YamlName(c.name) + ":\n";
    out += std::string("  type: ") + kJointStateControllerType + "\n";
    out += "  publish_rate: " + FormatDouble(c.publish_rate) + "\n";
  }
  for (const auto& c : config.position_controllers) {
    const PidGains& g = c.pid;
    out += YamlName(c.name) + ":\n";
    out += std::string("  type: ") +
           (c.gripper ? kGripperActionControllerType : kJointPositionControllerType) + "\n";
    out += "  joint: " + YamlName(c.joint) + "\n";
    if (c.gripper) {
      out += "  max_effort: " + FormatDouble(c.max_effort) + "\n";
      out += "  goal_tolerance: " + FormatDouble(c.goal_tolerance) + "\n";
      out += "  stall_velocity_threshold: " + FormatDouble(c.stall_velocity_threshold) + "\n";
      out += "  stall_timeout: " + FormatDouble(c.stall_timeout) + "\n";
      out += "  gains:\n    " + YamlName(c.joint) + ":";
    } else {
      out += "  pid:";
    }
    out += " {p: " + FormatDouble(g.p) + ", i: " + FormatDouble(g.i) + ", d: " + FormatDouble(g.d);
    if (-g.i_clamp_min == g.i_clamp_max) {
      out += ", i_clamp: " + FormatDouble(g.i_clamp_max);
    } else {
      out += ", i_clamp_min: " + FormatDouble(g.i_clamp_min) +
             ", i_clamp_max: " + FormatDouble(g.i_clamp_max);
    }
    out += std::string(", antiwindup: ") + (g.antiwindup ? "true" : "false") + "}\n";
  }
  return out;
}

}  // namespace armenv
