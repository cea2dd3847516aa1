#include "env/sim/env_config.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "base/io/input_file.h"
#include "base/io/text_io.h"
#include "base/io/yaml_input.h"
#include "env/sim/task.h"
#include "mjcf/model/distribution.h"

namespace armenv::sim {

namespace {

using model::YamlFail;
using model::YamlNumber;

int Integer(const std::string& source, const YAML::Node& node, const std::string& key) {
  const double v = YamlNumber(source, node, key);
  if (v != std::floor(v) || std::abs(v) > 1e9) YamlFail(source, node, key + " must be an integer");
  return static_cast<int>(v);
}

bool Bool(const std::string& source, const YAML::Node& node, const std::string& key) {
  if (node.IsScalar()) {
    const std::string& s = node.Scalar();
    if (s == "true" || s == "True" || s == "1") return true;
    if (s == "false" || s == "False" || s == "0") return false;
  }
  YamlFail(source, node, key + " must be true or false");
}

std::string Text(const std::string& source, const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) YamlFail(source, node, key + " must be a string");
  return node.Scalar();
}

// (source, `task:` node, out) => the task's name, the shared keys, and the task's own keys
// (checked by the task: CheckTaskConfig)
void ReadTask(const std::string& source, const YAML::Node& node, TaskConfig* task) {
  if (!node.IsMap()) YamlFail(source, node, "task must be a map");
  task->source = source;
  task->params = TaskParams();
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.Scalar();
    const YAML::Node v = it->second;
    if (key == "kind") {
      task->name = Text(source, v, "task.kind");
      if (!FindTask(task->name)) {
        YamlFail(source, v,
                 "task.kind must be one of " + TaskNames() + ", got '" + task->name + "'");
      }
    } else if (key == "control_cost_weight") {
      task->control_cost_weight = YamlNumber(source, v, "task." + key);
    } else if (key == "progress_weight") {
      task->progress_weight = YamlNumber(source, v, "task." + key);
      task->progress_weight_line = v.Mark().line + 1;
    } else if (key == "progress_gamma") {
      task->progress_gamma = YamlNumber(source, v, "task." + key);
      if (!(task->progress_gamma >= 0 && task->progress_gamma <= 1)) {
        YamlFail(
            source, v,
            "task.progress_gamma must be in [0, 1], got " + FormatDouble(task->progress_gamma));
      }
    } else {
      // the task's own key: held with its line, checked below once the task is known (kind
      // may come after it)
      task->params.SetNode(key, v);
    }
  }
  CheckTaskConfig(*task);
}

// (node, key) => a number for every joint, or a map {all: v, JOINT: v, ...}
void ReadJointValues(const std::string& source, const YAML::Node& node, const std::string& key,
                     JointValues* out) {
  out->given = true;
  out->all = 0;
  out->joints.clear();
  if (node.IsScalar()) {
    out->all = YamlNumber(source, node, key);
    return;
  }
  if (!node.IsMap()) YamlFail(source, node, key + " must be a number or a map {all: v, JOINT: v}");
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string name = it->first.Scalar();
    const double v = YamlNumber(source, it->second, key + "." + name);
    if (name == "all") {
      out->all = v;
      continue;
    }
    for (const auto& [other, unused] : out->joints) {
      if (other == name) YamlFail(source, it->first, key + ": joint '" + name + "' given twice");
    }
    out->joints.emplace_back(name, v);
  }
}

void ReadActuators(const std::string& source, const YAML::Node& node, ActuatorConfig* a) {
  if (!node.IsMap()) YamlFail(source, node, "actuators must be a map");
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.Scalar();
    const YAML::Node v = it->second;
    if (key == "lag") {
      ReadJointValues(source, v, "actuators.lag", &a->lag);
    } else if (key == "no_load_speed") {
      ReadJointValues(source, v, "actuators.no_load_speed", &a->no_load_speed);
    } else if (key == "action_delay") {
      a->action_delay = Integer(source, v, "actuators.action_delay");
    } else {
      YamlFail(source, it->first, "unknown key 'actuators." + key + "'");
    }
  }
}

// (node, key, out) => three numbers
void ReadPoint(const std::string& source, const YAML::Node& node, const std::string& key,
               std::vector<double>* out) {
  if (!node.IsSequence() || node.size() != 3) {
    YamlFail(source, node, key + " must be a list of three numbers (x, y, z), m");
  }
  out->clear();
  for (const auto& x : node) out->push_back(YamlNumber(source, x, key));
}

void ReadCartesian(const std::string& source, const YAML::Node& node, CartesianConfig* c) {
  if (!node.IsMap()) YamlFail(source, node, "cartesian must be a map");
  c->given = true;
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.Scalar();
    const YAML::Node v = it->second;
    const std::string full = "cartesian." + key;
    // the positive scalars
    double* scalar = key == "ee_step"        ? &c->ee_step
                     : key == "ee_rot_step"  ? &c->ee_rot_step
                     : key == "ik_damping"   ? &c->ik_damping
                     : key == "ik_posture"   ? &c->ik_posture
                     : key == "ik_bandwidth" ? &c->ik_bandwidth
                     : key == "max_lead"     ? &c->max_lead
                     : key == "max_rot_lead" ? &c->max_rot_lead
                     : key == "osc_kp"       ? &c->osc_kp
                     : key == "osc_kd"       ? &c->osc_kd
                     : key == "osc_kp_rot"   ? &c->osc_kp_rot
                     : key == "osc_kd_rot"   ? &c->osc_kd_rot
                     : key == "null_kp"      ? &c->null_kp
                     : key == "null_kd"      ? &c->null_kd
                                             : nullptr;
    if (scalar) {
      *scalar = YamlNumber(source, v, full);
      const bool damping = key == "osc_kd" || key == "osc_kd_rot" || key == "null_kd";
      const bool zero_ok = damping || key == "null_kp" || key == "osc_kp_rot" ||
                           key == "ik_posture" || key == "ik_bandwidth";
      if (!std::isfinite(*scalar) || *scalar < 0 || (!zero_ok && *scalar == 0)) {
        YamlFail(
            source, v,
            full + " must be " + (zero_ok ? ">= 0" : "> 0") + ", got " + FormatDouble(*scalar));
      }
      if (key == "ik_posture" && *scalar > 1) {
        YamlFail(source, v, full + " must be in [0, 1], got " + FormatDouble(*scalar));
      }
    } else if (key == "hold_orientation") {
      c->hold_orientation = Bool(source, v, full);
    } else if (key == "workspace") {
      if (!v.IsMap() || !v["low"] || !v["high"] || v.size() != 2) {
        YamlFail(source, v, "cartesian.workspace must be {low: [x, y, z], high: [x, y, z]}");
      }
      ReadPoint(source, v["low"], "cartesian.workspace.low", &c->workspace_low);
      ReadPoint(source, v["high"], "cartesian.workspace.high", &c->workspace_high);
      for (int i = 0; i < 3; ++i) {
        if (!(c->workspace_low[i] < c->workspace_high[i])) {
          YamlFail(source, v, "cartesian.workspace: low must be below high on every axis");
        }
      }
    } else {
      YamlFail(source, it->first, "unknown key '" + full + "'");
    }
  }
}

// (values, key) => "key: v" or "key: {all: v, J: v}" lines, indented by two
std::string WriteJointValues(const JointValues& v, const std::string& key) {
  if (v.joints.empty()) return "  " + key + ": " + FormatDouble(v.all) + "\n";
  std::string out = "  " + key + ": {all: " + FormatDouble(v.all);
  for (const auto& [name, x] : v.joints) out += ", \"" + name + "\": " + FormatDouble(x);
  return out + "}\n";
}

}  // namespace

std::string QuotedYaml(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      static const char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[(c >> 4) & 15];
      out += kHex[c & 15];
    } else {
      out += c;
    }
  }
  return out + "\"";
}

const YAML::Node* TaskParams::Find(const std::string& key) const {
  for (const auto& [k, v] : entries_) {
    if (k == key) return &v;
  }
  return nullptr;
}

void TaskParams::SetNode(const std::string& key, const YAML::Node& value) {
  for (auto& [k, v] : entries_) {
    if (k == key) {
      v = value;
      return;
    }
  }
  entries_.emplace_back(key, value);
}

void TaskParams::Set(const std::string& key, double value) {
  SetNode(key, YAML::Node(FormatDouble(value)));
}

void TaskParams::SetBool(const std::string& key, bool value) {
  SetNode(key, YAML::Node(value ? "true" : "false"));
}

void TaskParams::SetText(const std::string& key, const std::string& value) {
  SetNode(key, YAML::Node(value));
}

void TaskParams::Erase(const std::string& key) {
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    if (it->first == key) {
      entries_.erase(it);
      return;
    }
  }
}

const char* TorquePolicyName(TorquePolicy policy) {
  return policy == TorquePolicy::kReject ? "reject" : "clip";
}

const char* PositionPolicyName(PositionPolicy policy) {
  return policy == PositionPolicy::kReject ? "reject" : "clip";
}

EnvConfig ParseEnvConfigYaml(const std::string& text, const std::string& source) {
  EnvConfig c;
  YAML::Node root;
  try {
    root = LoadYaml(text, source);
  } catch (const YamlError& e) {
    throw std::invalid_argument(e.what());
  }
  if (!root || root.IsNull()) return c;
  if (!root.IsMap()) YamlFail(source, root, "expected a map of settings");
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string key = it->first.Scalar();
    const YAML::Node v = it->second;
    if (key == "timestep") {
      c.timestep = YamlNumber(source, v, key);
    } else if (key == "control_period") {
      c.control_period = YamlNumber(source, v, key);
    } else if (key == "max_episode_steps") {
      c.max_episode_steps = Integer(source, v, key);
    } else if (key == "torque_policy") {
      const std::string p = Text(source, v, key);
      if (p == "clip") {
        c.torque_policy = TorquePolicy::kClip;
      } else if (p == "reject") {
        c.torque_policy = TorquePolicy::kReject;
      } else {
        YamlFail(source, v, "torque_policy must be clip or reject, got '" + p + "'");
      }
    } else if (key == "position_policy") {
      const std::string p = Text(source, v, key);
      if (p == "clip") {
        c.position_policy = PositionPolicy::kClip;
      } else if (p == "reject") {
        c.position_policy = PositionPolicy::kReject;
      } else {
        YamlFail(source, v, "position_policy must be clip or reject, got '" + p + "'");
      }
    } else if (key == "site") {
      c.site = Text(source, v, key);
    } else if (key == "reset_noise") {
      c.reset_noise = YamlNumber(source, v, key);
    } else if (key == "divergence_reward") {
      c.divergence_reward = YamlNumber(source, v, key);
    } else if (key == "gravity_compensation") {
      c.gravity_compensation = Bool(source, v, key);
    } else if (key == "gripper_speed") {
      c.gripper_speed = YamlNumber(source, v, key);
      if (!(c.gripper_speed >= 0)) {
        YamlFail(source, v,
                 "gripper_speed must be >= 0 m/s (0: the model's finger velocity limit)");
      }
    } else if (key == "actuators") {
      ReadActuators(source, v, &c.actuators);
    } else if (key == "randomize") {
      ReadRandomizeYaml(source, v, &c.randomize);
    } else if (key == "cartesian") {
      ReadCartesian(source, v, &c.cartesian);
    } else if (key == "task") {
      ReadTask(source, v, &c.task);
    } else if (key == "scene") {
      ReadSceneYaml(source, v, &c.scene);
    } else {
      YamlFail(source, it->first, "unknown key '" + key + "'");
    }
  }
  return c;
}

EnvConfig RecommendedConfig(const std::string& task, const std::string& reward) {
  const TaskDef* def = FindTask(task);
  if (!def) throw std::invalid_argument("no task '" + task + "' (tasks: " + TaskNames() + ")");
  EnvConfig c;
  c.task.name = task;
  if (reward != "task") {
    if (!IsGoalTask(*def)) {
      throw std::invalid_argument("task " + task + " is not a goal task: it has no " + reward +
                                  " reward (goal tasks: " + GoalTaskNames() + ")");
    }
    c.task.params.SetText("reward", reward);
    (void)ReadGoalReward(c.task);  // a name that is no reward kind
  }
  if (def->recommend) def->recommend(&c);
  return c;
}

EnvConfig LoadEnvConfigFile(const std::string& path) {
  std::string text;
  if (std::string e = ReadInputFile(path, &text, kMaxConfigFileBytes); !e.empty()) {
    throw std::invalid_argument(path + ": cannot read the env config: " + e);
  }
  return ParseEnvConfigYaml(text, path);
}

std::string WriteEnvConfigYaml(const EnvConfig& c) {
  std::string out;
  out += "timestep: " + FormatDouble(c.timestep) + "\n";
  out += "control_period: " + FormatDouble(c.control_period) + "\n";
  out += "max_episode_steps: " + std::to_string(c.max_episode_steps) + "\n";
  out += std::string("torque_policy: ") + TorquePolicyName(c.torque_policy) + "\n";
  out += std::string("position_policy: ") + PositionPolicyName(c.position_policy) + "\n";
  out += "site: " + QuotedYaml(c.site) + "\n";
  out += "reset_noise: " + FormatDouble(c.reset_noise) + "\n";
  out += "divergence_reward: " + FormatDouble(c.divergence_reward) + "\n";
  // written only when on, so the config text (and the hashes over it) of existing setups stay
  if (c.gravity_compensation) out += "gravity_compensation: true\n";
  if (c.gripper_speed != 0) out += "gripper_speed: " + FormatDouble(c.gripper_speed) + "\n";
  if (c.actuators.any()) {
    out += "actuators:\n";
    if (c.actuators.lag.given) out += WriteJointValues(c.actuators.lag, "lag");
    if (c.actuators.no_load_speed.given) {
      out += WriteJointValues(c.actuators.no_load_speed, "no_load_speed");
    }
    if (c.actuators.action_delay != 0) {
      out += "  action_delay: " + std::to_string(c.actuators.action_delay) + "\n";
    }
  }
  out += WriteRandomizeYaml(c.randomize);
  if (c.cartesian.given) {
    const CartesianConfig& k = c.cartesian;
    out += "cartesian:\n";
    const CartesianConfig defaults;
    const std::pair<const char*, double CartesianConfig::*> scalars[] = {
        {"ee_step", &CartesianConfig::ee_step},
        {"ee_rot_step", &CartesianConfig::ee_rot_step},
        {"ik_damping", &CartesianConfig::ik_damping},
        {"ik_posture", &CartesianConfig::ik_posture},
        {"ik_bandwidth", &CartesianConfig::ik_bandwidth},
        {"max_lead", &CartesianConfig::max_lead},
        {"max_rot_lead", &CartesianConfig::max_rot_lead},
        {"osc_kp", &CartesianConfig::osc_kp},
        {"osc_kd", &CartesianConfig::osc_kd},
        {"osc_kp_rot", &CartesianConfig::osc_kp_rot},
        {"osc_kd_rot", &CartesianConfig::osc_kd_rot},
        {"null_kp", &CartesianConfig::null_kp},
        {"null_kd", &CartesianConfig::null_kd}};
    // the values that differ from the defaults (which read back the same when left out)
    for (const auto& [name, field] : scalars) {
      if (k.*field != defaults.*field) {
        out += std::string("  ") + name + ": " + FormatDouble(k.*field) + "\n";
      }
    }
    if (k.hold_orientation) out += "  hold_orientation: true\n";
    if (!k.workspace_low.empty()) {
      out += "  workspace: {low: [" + FormatDoubles(k.workspace_low, ", ") + "], high: [" +
             FormatDoubles(k.workspace_high, ", ") + "]}\n";
    }
  }
  out += WriteSceneYaml(c.scene);
  // the task: its name, the shared weight, its own keys (its TaskDef writes them), then the
  // progress term when on (the order of before the registry, so reach's text is unchanged)
  out += "task:\n";
  out += "  kind: " + c.task.name + "\n";
  out += "  control_cost_weight: " + FormatDouble(c.task.control_cost_weight) + "\n";
  const TaskDef* def = FindTask(c.task.name);
  if (!def) throw std::invalid_argument("config: no task '" + c.task.name + "'");
  out += def->write(c.task);
  if (c.task.progress_weight != 0) {
    out += "  progress_weight: " + FormatDouble(c.task.progress_weight) + "\n";
    out += "  progress_gamma: " + FormatDouble(c.task.progress_gamma) + "\n";
  }
  return out;
}

}  // namespace armenv::sim
