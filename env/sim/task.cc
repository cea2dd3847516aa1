// The task registry, the checks every task's config section gets, and what tasks share.
#include "env/sim/task.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <stdexcept>

#include "base/io/text_io.h"
#include "base/mujoco/mujoco_handles.h"
#include "mjcf/model/distribution.h"

namespace armenv::sim {

// the task files' definitions
extern const TaskDef kNoneTaskDef;       // task_none.cc
extern const TaskDef kReachTaskDef;      // task_reach.cc
extern const TaskDef kTrackTaskDef;      // task_track.cc
extern const TaskDef kPushTaskDef;       // task_push.cc
extern const TaskDef kPickPlaceTaskDef;  // task_pick_place.cc
extern const TaskDef kLiftTaskDef;       // task_lift.cc

namespace {

// The registry: one line per task. An explicit list rather than static registrars (an object
// in each task file whose constructor registers the task before main): the tasks live in the
// static library armenv_sim, and a linker copies an object file out of a static library only
// when something references it, so a self-registering task_push.o that nothing names would
// vanish from every binary without a word (unless each one linked with --whole-archive); and a
// registrar runs in an unspecified order relative to other files' static initialisers, so a
// static elsewhere that looked a task up could find the registry still empty. This list names
// every TaskDef (so the linker keeps them), holds only pointers to constant-initialised
// objects (so it is ready before any code runs), and puts the tasks in one visible order.
constexpr const TaskDef* kRegistry[] = {
    &kNoneTaskDef, &kReachTaskDef, &kTrackTaskDef, &kPushTaskDef, &kPickPlaceTaskDef, &kLiftTaskDef,
};

// the keys of the `task:` section that are not a task's own: TaskConfig's shared fields
constexpr const char* kSharedKeys[] = {"kind", "control_cost_weight", "progress_weight",
                                       "progress_gamma"};

bool HasKey(const TaskDef& def, const std::string& key) {
  for (const char* const* k = def.keys; k && *k; ++k) {
    if (key == *k) return true;
  }
  return false;
}

// (def) => "a, b, c" (its keys) or "none"
std::string KeyList(const TaskDef& def) {
  std::string out;
  for (const char* const* k = def.keys; k && *k; ++k)
    out += (out.empty() ? "" : ", ") + std::string(*k);
  return out.empty() ? "none" : out;
}

// (source, node or null, message) => throws "SOURCE:LINE: MESSAGE" or "SOURCE: MESSAGE"
[[noreturn]] void FailNode(const std::string& source, const YAML::Node* node,
                           const std::string& message) {
  if (node && node->Mark().line >= 0) model::YamlFail(source, *node, message);
  throw std::invalid_argument(source + ": " + message);
}

// (key, message) => "task.KEY MESSAGE", or "task.KEYMESSAGE" for a message that goes on with
// the key's path ("[2].q: ...")
std::string KeyMessage(const char* key, const std::string& message) {
  const bool path = !message.empty() && (message[0] == '[' || message[0] == '.');
  return "task." + std::string(key) + (path ? "" : " ") + message;
}

}  // namespace

TaskRegistryView TaskRegistry() { return {std::begin(kRegistry), std::end(kRegistry)}; }

const TaskDef* FindTask(const std::string& name) {
  for (const TaskDef* def : kRegistry) {
    if (name == def->name) return def;
  }
  return nullptr;
}

std::string TaskNames() {
  std::string out;
  for (const TaskDef* def : kRegistry) out += (out.empty() ? "" : ", ") + std::string(def->name);
  return out;
}

bool IsGoalTask(const TaskDef& def) { return HasKey(def, "reward"); }

std::string GoalTaskNames() {
  std::string out;
  for (const TaskDef* def : kRegistry) {
    if (IsGoalTask(*def)) out += (out.empty() ? "" : ", ") + std::string(def->name);
  }
  return out;
}

void CheckTaskConfig(const TaskConfig& config) {
  const TaskDef* def = FindTask(config.name);
  if (!def) {
    throw std::invalid_argument(config.source + ": task.kind: no task '" + config.name +
                                "' (tasks: " + TaskNames() + ")");
  }
  for (const auto& [key, node] : config.params.entries()) {
    if (HasKey(*def, key)) continue;
    const auto shared = std::find(std::begin(kSharedKeys), std::end(kSharedKeys), key);
    if (shared != std::end(kSharedKeys)) {
      FailNode(config.source, &node,
               "task." + key + " is a shared key, not one of task " + def->name + "'s own");
    }
    // a key of another task, or of none
    for (const TaskDef* other : kRegistry) {
      if (other != def && HasKey(*other, key)) {
        FailNode(config.source, &node,
                 "task." + key + " is a key of task " + other->name + ", not of task " + def->name +
                     " (its keys: " + KeyList(*def) + ")");
      }
    }
    FailNode(config.source, &node,
             "unknown key 'task." + key + "' (task " + def->name + "'s keys: " + KeyList(*def) +
                 "; every task's: control_cost_weight, progress_weight, progress_gamma)");
  }
  if (def->check) def->check(config);
}

double TaskParamReader::Number(const char* key, double fallback) const {
  const YAML::Node* node = Find(key);
  if (!node) return fallback;
  double v = 0;
  if (!node->IsScalar() || !ParseDouble(node->Scalar(), &v) || !std::isfinite(v)) {
    Fail(key, "must be a finite number");
  }
  return v;
}

bool TaskParamReader::Bool(const char* key, bool fallback) const {
  const YAML::Node* node = Find(key);
  if (!node) return fallback;
  if (node->IsScalar()) {
    const std::string& s = node->Scalar();
    if (s == "true" || s == "True" || s == "1") return true;
    if (s == "false" || s == "False" || s == "0") return false;
  }
  Fail(key, "must be true or false");
}

std::string TaskParamReader::Text(const char* key, const std::string& fallback) const {
  const YAML::Node* node = Find(key);
  if (!node) return fallback;
  if (!node->IsScalar()) Fail(key, "must be a string");
  return node->Scalar();
}

void TaskParamReader::Fail(const char* key, const std::string& message) const {
  FailNode(config_.source, Find(key), KeyMessage(key, message));
}

void TaskParamReader::FailAt(const YAML::Node& node, const char* key,
                             const std::string& message) const {
  FailNode(config_.source, node.Mark().line >= 0 ? &node : Find(key), KeyMessage(key, message));
}

int FittedGoalEpisodeSteps(const mjModel* m, int site) {
  constexpr int kFetchEpisodeSteps = 50;
  constexpr double kFetchScaleLength = 0.8;  // m, shoulder to tool
  DataPtr d0 = MakeData(m);
  mj_kinematics(m, d0.get());
  const int shoulder_joint = m->actuator_trnid[2 * std::min(1, m->nu - 1)];
  double rel[3];
  mju_sub3(rel, d0->site_xpos + 3 * site, d0->xanchor + 3 * shoulder_joint);
  const double scale = std::max(1.0, std::sqrt(mju_norm3(rel) / kFetchScaleLength));
  return static_cast<int>(std::ceil(scale * kFetchEpisodeSteps / 25.0 - 1e-9)) * 25;
}

EnvConfig FitConfigToArm(const EnvConfig& config, const mjModel* arm, const std::string& xml_name) {
  const TaskDef* def = FindTask(config.task.name);
  if (!def || !def->fit) return config;
  EnvConfig out = config;
  def->fit(&out, arm, xml_name);
  return out;
}

std::unique_ptr<const Task> MakeTask(const TaskConfig& config, const ArmPhysics& physics) {
  CheckTaskConfig(config);
  return FindTask(config.name)->make(config, physics);
}

const char* GoalRewardName(GoalReward kind) {
  switch (kind) {
    case GoalReward::kSparse:
      return "sparse";
    case GoalReward::kDense:
      return "dense";
    case GoalReward::kTask:
      break;
  }
  return "task";
}

bool ParseGoalReward(const std::string& name, GoalReward* kind) {
  for (GoalReward k : {GoalReward::kTask, GoalReward::kSparse, GoalReward::kDense}) {
    if (name == GoalRewardName(k)) {
      *kind = k;
      return true;
    }
  }
  return false;
}

std::vector<OptionDecl> Task::ResetOptionFields(const ArmPhysics& physics) const {
  std::vector<OptionDecl> out;
  if (target_option_size() != 3) return out;
  const double r = physics.reach_radius;
  for (const char* name : {"target_x", "target_y", "target_z"}) out.push_back({name, "m", -r, r});
  return out;
}

double GoalDistance(const double* achieved, const double* desired, int n) {
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double d = achieved[i] - desired[i];
    sum += d * d;
  }
  return std::sqrt(sum);
}

double GoalRewardValue(GoalReward kind, double threshold, const double* achieved,
                       const double* desired, int n) {
  const double distance = GoalDistance(achieved, desired, n);
  if (kind == GoalReward::kDense) return -distance;
  return distance < threshold ? 0.0 : -1.0;
}

GoalReward ReadGoalReward(const TaskConfig& config) {
  const TaskParamReader r(config);
  const std::string name = r.Text("reward", GoalRewardName(GoalReward::kTask));
  GoalReward kind = GoalReward::kTask;
  if (!ParseGoalReward(name, &kind)) {
    r.Fail("reward", "must be task, sparse or dense, got '" + name + "'");
  }
  return kind;
}

double ControlCost(const ArmPhysics& physics, const double* effort) {
  const auto& joints = physics.joints;
  double cost = 0;
  for (size_t k = 0; k < joints.size(); ++k) {
    const double limit = std::max(std::abs(joints[k].effort_low), std::abs(joints[k].effort_high));
    const double u = std::isfinite(limit) && limit > 0 ? effort[k] / limit : effort[k];
    cost += u * u;
  }
  return cost;
}

}  // namespace armenv::sim
