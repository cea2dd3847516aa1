// The Task seam: what an episode is for (dm_control's "environment = physics + task").
//
// A Task is constant, shared by every env of one ArmModel like the physics it reads, and owns
// the task's part of an episode: its observation fields, how an episode starts (the target it
// draws), the target at each step, the reward and the termination. The env keeps the per-env
// data (the target vector, the RNG) and calls the task at fixed points:
//
//   Reset:  InitialiseEpisode (before the state is reset: it may draw from the RNG and use the
//           env's mjData as scratch) -> state reset -> objects placed -> StartEpisode ->
//           UpdateTarget(0, q0)
//   Step:   substeps -> UpdateTarget(time, q0) -> (kinematics refreshed when reads_kinematics())
//           -> Evaluate (unless the step diverged)
//
// A task may also complete the start after the objects are placed (StartEpisode: the object
// tasks' start pose and goal), and complete the config from the arm's size before the scene
// is composed (TaskDef::fit: their table and object sized to the arm).
//
// Tasks by name: each task is one file (task_none.cc, task_reach.cc, task_track.cc,
// task_push.cc, task_pick_place.cc, task_lift.cc; the object tasks share task_object.h) that
// defines a TaskDef (its name, its own config keys, how it reads and checks them, writes them
// back, the settings it recommends, and its factory) and a class implementing Task (its
// observation fields, reset options, reward and success); the registry (task.cc) lists every
// TaskDef, one line each. MakeTask picks the task by TaskConfig::name; a task outside the
// registry can still be handed to ArmModel::FromStringsWithTask as a TaskFactory (docs/env.md
// "Adding a task"). Every method called from Env::Step allocates nothing.
#pragma once

#include <mujoco/mujoco.h>

#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "env/sim/arm_physics.h"
#include "env/sim/env_config.h"
#include "env/sim/spec.h"

namespace armenv::sim {

// the reward of a goal task (Gymnasium-Robotics' goal-env convention), the task key `reward`
enum class GoalReward {
  kTask,    // "task": the task's own (shaped) reward, as before goal envs existed
  kSparse,  // "sparse": 0 when the achieved goal is within the threshold of the desired one, else
            // -1
  kDense,   // "dense": -|achieved - desired|
};
// (kind) => "task", "sparse" or "dense"
const char* GoalRewardName(GoalReward kind);
// (name) => its kind, false for an unknown name
bool ParseGoalReward(const std::string& name, GoalReward* kind);

// a goal task's goals: the observation fields holding the achieved goal and the desired one
// (equal sizes), the success threshold on their distance and the reward kind; `achieved` empty
// for a task that is not a goal task
struct GoalDecl {
  std::string achieved;  // e.g. "ee_pos" (reach), "object_pos" (push)
  std::string desired;   // e.g. "target"
  int size = 0;          // values in each
  double threshold = 0;  // m: success is GoalDistance < threshold
  GoalReward reward = GoalReward::kTask;
  // success ends the episode (terminated): what a client's compute_terminated returns for goals
  // within the threshold
  bool terminates = false;
};

// (achieved (n), desired (n)) => sqrt(sum_i (achieved_i - desired_i)^2), summed in index order:
// the one definition of a goal distance (clients relabelling goals sum in the same order, so
// they get the same double)
double GoalDistance(const double* achieved, const double* desired, int n);
// (kind kSparse or kDense, threshold m, achieved (n), desired (n)) => the goal reward: sparse
// -1.0 unless GoalDistance < threshold (then 0.0), dense -GoalDistance
double GoalRewardValue(GoalReward kind, double threshold, const double* achieved,
                       const double* desired, int n);
// (task config) => its key `reward` ("task", "sparse" or "dense"; kTask when not given); throws
// std::invalid_argument "SOURCE:LINE: task.reward must be task, sparse or dense, got 'X'" (a goal
// task's check and factory read it with this)
GoalReward ReadGoalReward(const TaskConfig& config);

// what one step did for the task
struct TaskOutcome {
  double reward = 0;
  bool success = false;     // the task's goal is met after this step (reach: within threshold)
  bool terminated = false;  // the task ends the episode (terminated, discount 0)
};

class Task {
 public:
  virtual ~Task() = default;

  // the task's name in specs and messages ("none", "reach", "track")
  virtual const char* name() const = 0;
  // the radius of a point target's success region, m (renders draw the target this size);
  // 0 for tasks without one
  virtual double success_threshold() const { return 0; }
  // the goals of a goal task (reach, push, pick_place, lift), `achieved` empty otherwise; with
  // a reward kind sparse or dense, Evaluate's reward is GoalRewardValue of the achieved and
  // desired goal fields as observed after the step, and nothing else (no control cost, no
  // progress term: the env checks), so a client recomputes it bit for bit from the observation
  virtual GoalDecl goal() const { return {}; }
  // size of the env's target vector (the observation field "target"): reach 3, track nu
  virtual int target_size() const = 0;
  // values of the target a reset may give (ResetOptions::target; reach 3), 0 = not accepted
  virtual int target_option_size() const { return 0; }
  // the reset options of the target (the wire's names of ResetOptions::target's values, their
  // unit and range): target_x, target_y, target_z inside the reach radius's box (m) for a task
  // whose target_option_size is 3, none otherwise
  virtual std::vector<OptionDecl> ResetOptionFields(const ArmPhysics& physics) const;
  // the task's observation fields, placed after ee_pos: the target vector's layout (their sizes
  // add up to target_size; each built-in task declares one field, "target")
  virtual std::vector<FieldDecl> ObservationFields(const ArmPhysics& physics) const = 0;
  // fields the task derives from the state and its target each time the env observes, placed
  // right after the target's fields (reach with observe_offset: "target_rel_pos"); none by
  // default
  virtual std::vector<FieldDecl> StateFields(const ArmPhysics& physics) const {
    (void)physics;
    return {};
  }
  // (physics, data with kinematics current, target) => the StateFields' values (their total
  // size); allocates nothing
  virtual void ObserveState(const ArmPhysics& physics, const mjData* d, const double* target,
                            double* out) const {
    (void)physics, (void)d, (void)target, (void)out;
  }

  // (physics, scratch data, rng, given target (target_option_size) or null) => target
  // (target_size) of a new episode; runs before the env resets the state, so `scratch` may be
  // used freely
  virtual void InitialiseEpisode(const ArmPhysics& physics, mjData* scratch, std::mt19937_64* rng,
                                 const double* given_target, double* target) const {
    (void)physics, (void)scratch, (void)rng, (void)given_target, (void)target;
  }
  // the same with randomisation (randomize.h): `region` in [0, 1] is the episode's drawn
  // target_region, the fraction of each joint's range around qpos0 that a reach target's joint
  // configuration is drawn from (1 = the whole range, exactly InitialiseEpisode); tasks without
  // a region ignore it
  virtual void InitialiseEpisodeIn(const ArmPhysics& physics, mjData* scratch, std::mt19937_64* rng,
                                   const double* given_target, double region,
                                   double* target) const {
    (void)region;
    InitialiseEpisode(physics, scratch, rng, given_target, target);
  }
  // (physics, data after the state reset with the scene's objects placed, rng, given target
  // (target_option_size) or null, whether the reset gave the arm's qpos, whether it gave the
  // objects' poses) => the episode's start completed: a task may move the arm to its start
  // pose and draw its target from where the objects stand (push, pick_place, lift: the goal
  // from the object's position). Runs right after the objects are placed (before the
  // randomisation's draws and the kinematics); writes qpos only; allocates nothing. Nothing by
  // default.
  virtual void StartEpisode(const ArmPhysics& physics, mjData* d, std::mt19937_64* rng,
                            const double* given_target, bool qpos_given, bool objects_given,
                            double* target) const {
    (void)physics, (void)d, (void)rng, (void)given_target, (void)qpos_given, (void)objects_given,
        (void)target;
  }
  // (time since reset s, q0 (nu) the episode's initial actuated-joint positions) => target
  // (target_size) at that time; after the reset (time 0) and after every step
  virtual void UpdateTarget(double time, const double* q0, double* target) const {
    (void)time, (void)q0, (void)target;
  }
  // (time, q0 (nu), q_ref (nu)) => the joint reference the task asks the arm to follow, true;
  // false (q_ref untouched) for tasks without one
  virtual bool JointReference(double time, const double* q0, double* q_ref) const {
    (void)time, (void)q0, (void)q_ref;
    return false;
  }
  // whether Evaluate reads positions-derived quantities (site_xpos): the env refreshes them
  virtual bool reads_kinematics() const { return false; }
  // (physics, data with kinematics current, target) => the potential phi of the state for the
  // potential-based progress term w * (gamma * phi(s') - phi(s)) the env adds to the reward
  // when TaskConfig::progress_weight is not 0 (phi = 0 after a terminal step); 0 for a task
  // without one. reach: -distance from the tool to the target.
  virtual double Potential(const ArmPhysics& physics, const mjData* d, const double* target) const {
    (void)physics, (void)d, (void)target;
    return 0;
  }
  // (physics, data after the step, applied effort (nu), target (target_size)) => outcome
  virtual TaskOutcome Evaluate(const ArmPhysics& physics, const mjData* d, const double* effort,
                               const double* target) const = 0;
};

// (task config, physics) => a task; throws std::invalid_argument naming the config key
using TaskFactory =
    std::function<std::unique_ptr<const Task>(const TaskConfig&, const ArmPhysics&)>;

// one registered task: everything the config, the CLI and the server need to know of it.
// A literal type (pointers only), so the registry is constant-initialised: no static
// initialisation order to get wrong.
struct TaskDef {
  const char* name;     // "reach": TaskConfig::name, the config's task.kind, --task, the spec
  const char* summary;  // one line for --help and docs
  // its own config keys under `task:`, null-terminated (a key no task has is unknown; a key
  // of another task is named as that task's)
  const char* const* keys;
  // (config) => nothing; reads and checks the task's keys, throwing std::invalid_argument
  // "SOURCE:LINE: task.KEY ..." (TaskParamReader::Fail) for a bad value
  void (*check)(const TaskConfig& config);
  // (config, physics) => the task (what MakeTask returns)
  std::unique_ptr<const Task> (*make)(const TaskConfig& config, const ArmPhysics& physics);
  // (config) => the task's keys as YAML lines "  key: value\n" that read back to the same
  // values (WriteEnvConfigYaml)
  std::string (*write)(const TaskConfig& config);
  // (config) => the task's recommended settings applied (RecommendedConfig); null = none
  void (*recommend)(EnvConfig* config);
  // (config, the arm's model compiled alone, its MJCF's name) => the config completed from the
  // arm's size before the scene is composed (ArmModel::Load): a scene sized to the arm when the
  // config has none, the defaults that depend on the object's size; throws
  // std::invalid_argument naming the file, line and key. Null = nothing to fit.
  void (*fit)(EnvConfig* config, const mjModel* arm, const std::string& xml_name) = nullptr;
};

// (the arm compiled alone, its tool site's id) => the goal tasks' recommended episode length:
// Fetch's 50 steps for an arm of Fetch's size (0.8 m stretched from the shoulder to the tool at
// qpos0; the desk arm's 0.78), longer by the square root of the size (a larger arm moves its
// tool as a pendulum of its length: the time scales as its root), rounded up to 25 (the paper
// arm: 100)
[[nodiscard]] int FittedGoalEpisodeSteps(const mjModel* arm, int site);

// (config, the arm compiled alone, its MJCF's name) => the config completed by its task's
// TaskDef::fit (unchanged for a task without one or outside the registry)
[[nodiscard]] EnvConfig FitConfigToArm(const EnvConfig& config, const mjModel* arm,
                                       const std::string& xml_name);

// the registry, in its list's order (task.cc)
struct TaskRegistryView {
  const TaskDef* const* begin_;
  const TaskDef* const* end_;
  const TaskDef* const* begin() const { return begin_; }
  const TaskDef* const* end() const { return end_; }
};
TaskRegistryView TaskRegistry();
// (name) => its TaskDef, or null
const TaskDef* FindTask(const std::string& name);
// () => "none, reach, track": the registered names, for messages
std::string TaskNames();
// (def) => whether it is a goal task: it takes the key `reward` (task, sparse or dense)
bool IsGoalTask(const TaskDef& def);
// () => "reach, ...": the registered goal tasks' names, for messages
std::string GoalTaskNames();
// (config) => nothing; throws std::invalid_argument naming the source, line and key when the
// task is not registered, a key of TaskConfig::params is not the task's (naming the task it
// belongs to, if any), or the task's check refuses a value
void CheckTaskConfig(const TaskConfig& config);

// reading a task's keys from TaskConfig::params, for TaskDef::check and make; every value
// read is checked, and messages name source, line and key ("cfg.yaml:7: task.steps ...")
class TaskParamReader {
 public:
  explicit TaskParamReader(const TaskConfig& config) : config_(config) {}
  const YAML::Node* Find(const char* key) const { return config_.params.Find(key); }
  // (key, default) => the value given (a finite number / true or false / a string), else the
  // default
  double Number(const char* key, double fallback) const;
  bool Bool(const char* key, bool fallback) const;
  std::string Text(const char* key, const std::string& fallback) const;
  // (key, message) => throws "SOURCE:LINE: task.KEY MESSAGE" (the line when the value came
  // from a file)
  [[noreturn]] void Fail(const char* key, const std::string& message) const;
  // (node inside the key's value, key, message) => the same at that node's line
  [[noreturn]] void FailAt(const YAML::Node& node, const char* key,
                           const std::string& message) const;

 private:
  const TaskConfig& config_;
};

// (config, physics) => the task TaskConfig::name names, after CheckTaskConfig
[[nodiscard]] std::unique_ptr<const Task> MakeTask(const TaskConfig& config,
                                                   const ArmPhysics& physics);

// the track task's `steps` key from and to step sequences (armenv tune and rollout build
// track configs in code): (steps) => the YAML list [{time: t, q: [...]}, ...]
YAML::Node StepSequenceNode(const std::vector<TrackStep>& steps);
// (config) => its track steps; empty when it has none; throws as the track task's check does
std::vector<TrackStep> StepSequenceOf(const TaskConfig& config);

// (physics, applied effort (nu)) => sum_k (effort_k / limit_k)^2, the effort relative to the
// limit max(|low|, |high|) when it is finite and > 0, else the effort itself
double ControlCost(const ArmPhysics& physics, const double* effort);

}  // namespace armenv::sim
