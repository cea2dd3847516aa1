// Env configuration: timing, episode length, action policy and the task, with defaults.
//
// An EnvConfig is part of the (immutable) ArmModel: every env built on one ArmModel shares it.
// It can be written to and read from YAML (`armenv rollout --config FILE`, and the `config`
// attribute of rollout HDF5 files):
//
//   timestep: 0.001            # physics timestep, s
//   control_period: 0.02       # one env step, s (must be a whole number of timesteps)
//   max_episode_steps: 500     # truncation
//   torque_policy: clip        # clip | reject (torque actions outside the effort limits)
//   position_policy: clip      # clip | reject (position targets outside the action bounds)
//   site: tool                 # end-effector site
//   reset_noise: 0             # uniform qpos noise at reset, +- rad (or m)
//   divergence_reward: 0       # reward of a step that diverged
//   gravity_compensation: false  # position mode: PID + MuJoCo's bias force (qfrc_bias)
//   gripper_speed: 0           # m/s a gripper finger's target moves (controller.h, step 0);
//                              # 0 = the model's finger velocity limit (the spec's
//                              # end_effector.limits.velocity)
//   actuators:                 # the actuator model (controller.h); each a number for every
//     lag: 0.02                #   joint or a map {all: v, JOINT: v}: lag τ, s
//     no_load_speed: {all: 3}  #   torque-speed limit ω0, rad/s or m/s
//     action_delay: 1          #   control steps
//   randomize: {...}           # per-episode draws (randomize.h, docs/env.md "Randomisation")
//   cartesian:                 # the Cartesian action modes (action_modes.h)
//     ee_step: 0.05            #   m per step at |a| = 1 (default 1.25/s x reach x period)
//     ee_rot_step: 0.05        #   rad per step (default 2.5 rad/s x control_period)
//     ik_damping: 0.05         #   damped least squares' lambda, m
//     ik_posture: 0.1          #   null-space pull toward the middle of the joint ranges
//     ik_bandwidth: 0          #   rad/s, the IK reference model + feed-forward (0 = off)
//     max_lead: 0.1            #   m the goal may lead the tool (default 4 x ee_step)
//     workspace: {low: [x, y, z], high: [x, y, z]}  # m; default +-the reach radius
//     osc_kp: 150              #   OSC gains (osc_kd, osc_kp_rot, osc_kd_rot, null_kp, null_kd)
//     hold_orientation: false  #   the position modes keep the tool's start orientation
//   scene: {table: ..., objects: [...], obstacles: [...]}  # scene.h
//   task:                      # the task, by name, and its own keys (task.h, docs/env.md "Tasks")
//     kind: reach              # a registered task: none | reach | track | push | pick_place | lift
//     control_cost_weight: 0.001  # every task: the weight of its control cost term
//     progress_weight: 0       # every task: potential-based progress term (0 = off)
//     progress_gamma: 0.99     #   its discount
//     success_threshold: 0.05  # the task's own keys (here reach's); a key of another task
//                              # or an unknown key is an error naming file, line and key
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "env/sim/randomize.h"
#include "env/sim/scene.h"

namespace armenv::sim {

// what happens to a torque action outside the actuator's effort limits
enum class TorquePolicy {
  kClip,    // clipped to [low, high] (the applied effort is what the observation reports)
  kReject,  // the whole request is rejected with an error, state unchanged
};

// what happens to a position target outside the position action bounds (the joint range; for
// an unlimited joint the finite bounds ArmModel gives it)
enum class PositionPolicy {
  kClip,    // clipped to [low, high]; the step result reports action_clipped
  kReject,  // the whole request is rejected with an error, state unchanged
};

// one segment of a piecewise-constant joint reference: from `time` (s since reset) on, the
// reference is `q` (one value per actuated joint, rad or m), until the next step's time (the
// track task's `steps`, and armenv tune's step sequences)
struct TrackStep {
  double time = 0;
  std::vector<double> q;
};

// a task's own config keys as given: the `task:` section without `kind` and the keys every task
// shares, in the file's order. The task named by TaskConfig::name reads and validates them
// (task.h, TaskDef); values set in code are YAML scalars or trees like the file's.
class TaskParams {
 public:
  // (key) => its value, or null when not given
  const YAML::Node* Find(const std::string& key) const;
  bool Has(const std::string& key) const { return Find(key) != nullptr; }
  // (key, value) => given (replacing an earlier value of the key); numbers are written at
  // round-trip precision, so they read back bit for bit
  void Set(const std::string& key, double value);
  void SetBool(const std::string& key, bool value);
  void SetText(const std::string& key, const std::string& value);
  // the node is held as it is (parsed nodes carry their line for messages)
  void SetNode(const std::string& key, const YAML::Node& value);
  void Erase(const std::string& key);
  bool empty() const { return entries_.empty(); }
  const std::vector<std::pair<std::string, YAML::Node>>& entries() const { return entries_; }

 private:
  std::vector<std::pair<std::string, YAML::Node>> entries_;  // (key, value) in the file's order
};

// the `task:` section: which task, the keys every task shares, and the task's own
struct TaskConfig {
  // the task's registered name (task.h TaskRegistry: "none", "reach", "track"); YAML `kind`
  std::string name = "none";
  // where `params` came from, for messages ("config" for values set in code)
  std::string source = "config";
  // the weight w of the task's control cost term -w * sum_k (effort_k / effort_limit_k)^2
  // (reach and track; none has no reward)
  double control_cost_weight = 1e-3;
  // weight w of the potential-based progress term w * (gamma * phi(s') - phi(s)) the env adds
  // to the reward, phi the task's Potential (reach: -distance to the target; Ng, Harada and
  // Russell 1999: it leaves the optimal policies unchanged); 0 = off. progress_gamma is the
  // gamma of that term (the learner's discount).
  double progress_weight = 0;
  double progress_gamma = 0.99;
  // the 1-based line of progress_weight in `source`, 0 when it was not read from a file (for
  // the goal reward's check, which names it)
  int progress_weight_line = 0;
  // the task's own keys (reach: success_threshold, terminate_on_success,
  // collision_free_targets, success_reward; track: steps, trajectory_file)
  TaskParams params;
};

// cartesian.ik_bandwidth: fitted to the arm at load (see CartesianConfig::ik_bandwidth)
constexpr double kFitIkBandwidth = -1;
// rad/s, the fitted bandwidth on an arm whose PID alone is slow: the best of 8, 12, 15, 18, 25 on
// the paper arm's push (docs/env.md "Solvability")
constexpr double kFittedIkBandwidth = 15;
// an arm's PID is slow when one arm joint's PD loop on its own inertia decays with a time
// constant of more than this many control periods (the desk arm's slowest: 1.6, the paper
// arm's: 46)
constexpr double kSlowPidPeriods = 4;

// the Cartesian action modes (action_modes.h); 0 = the default named
struct CartesianConfig {
  // m per control step at |a| = 1; 0 = 1.25/s x the reach radius x control_period (Fetch's
  // 0.05 m per 0.04 s on its ~1 m arm, scaled to the arm)
  double ee_step = 0;
  double ee_rot_step = 0;    // rad per control step; 0 = 2.5 rad/s x control_period
  double ik_damping = 0.05;  // the damped least squares' lambda, m
  // the IK's posture term: each step draws the targets by this fraction of their distance to
  // the middle of each limited joint's range, in the Jacobian's null space (0 = off)
  double ik_posture = 0.1;
  // rad/s: > 0 puts a reference model between the IK's joint targets and the PID: a critically
  // damped second-order filter of this bandwidth, fed the targets and their per-step velocity,
  // integrated at every substep; the PID tracks the filter's output, and the mass matrix times
  // the filter's acceleration is added to its effort (computed-torque feed-forward). 0 = off:
  // the PID tracks the IK's target step by itself (the behaviour before the key).
  // kFitIkBandwidth (< 0; the object tasks' recommended config, never read from YAML): fitted to
  // the arm when it is loaded (ArmModel: kFittedIkBandwidth when its PID alone is slow, else 0)
  double ik_bandwidth = 0;
  double max_lead = 0;      // m the goal may be ahead of the tool; 0 = 4 x ee_step
  double max_rot_lead = 0;  // rad; 0 = 4 x ee_rot_step
  // m, world frame: ee_pos's box and the goal's bounds; empty = +-the reach radius
  std::vector<double> workspace_low, workspace_high;  // (3) each
  // operational-space gains, 1/s^2 and 1/s (accelerations: the mass matrix scales them);
  // a damping < 0 means critical, 2 sqrt(kp)
  double osc_kp = 150, osc_kd = -1, osc_kp_rot = 150, osc_kd_rot = -1;
  double null_kp = 10, null_kd = -1;  // the null-space posture term toward the episode's q0
  // the position modes (ee_delta_pos, ee_pos, ee_delta_cyl) hold the tool's orientation at
  // the episode's start (their IK solves for the position and that orientation), as Fetch's
  // and panda-gym's position actions keep the gripper pointing down; off: the orientation is
  // left free (the IK solves for the position alone)
  bool hold_orientation = false;
  bool given = false;  // the section was in the config (written back then)
};

// a value per actuated joint, as the config gives it: `all` for every joint, then overrides by
// joint name (resolved against the model's joints by ArmModel, which names an unknown one)
struct JointValues {
  bool given = false;
  double all = 0;
  std::vector<std::pair<std::string, double>> joints;  // (name, value), in the file's order
  // (joint name) => its value: the override, else `all`
  double For(const std::string& joint) const {
    for (const auto& [name, v] : joints) {
      if (name == joint) return v;
    }
    return all;
  }
};

// the actuator model of every joint (controller.h): off by default
struct ActuatorConfig {
  JointValues lag;            // s, first-order lag time constant τ (0 = none)
  JointValues no_load_speed;  // rad/s or m/s, torque-speed limit ω0 (0 = none)
  int action_delay = 0;       // control steps between an action and its application
  bool any() const { return lag.given || no_load_speed.given || action_delay != 0; }
};

struct EnvConfig {
  double timestep = 0.001;       // physics timestep, s (replaces the MJCF's option timestep)
  double control_period = 0.02;  // env step, s; the paper's 50 Hz
  int max_episode_steps = 500;   // steps before truncation
  TorquePolicy torque_policy = TorquePolicy::kClip;
  PositionPolicy position_policy = PositionPolicy::kClip;
  std::string site = "tool";     // end-effector site name
  double reset_noise = 0;        // uniform noise added to qpos0 at reset, +- (rad or m)
  double divergence_reward = 0;  // reward reported for a step that diverged
  // position mode: each joint's effort is PID + MuJoCo's bias force at that joint (qfrc_bias:
  // gravity, Coriolis and centrifugal terms at the current state, computed by mj_step1), clamped
  // to the effort limits, so a PD holds a pose without the gravity sag p x error = g(q). Off
  // by default: the paper's controllers (PD under ROS) had no feed-forward.
  bool gravity_compensation = false;
  // m/s, the gripper finger's speed limit in position modes (controller.h, step 0); 0 = the
  // MJCF's velocity limit of the finger (numeric armenv_velocity_limit_FINGER: the spec's
  // end_effector.limits.velocity; none there: no limit)
  double gripper_speed = 0;
  ActuatorConfig actuators;
  CartesianConfig cartesian;
  TaskConfig task;
  // per-episode draws (randomize.h); empty = off, exactly the results without the section
  RandomizeConfig randomize;
  // a table, objects and obstacles composed into the model (scene.h); empty = the MJCF alone
  SceneConfig scene;
};

const char* TorquePolicyName(TorquePolicy policy);
// (text) => a YAML double-quoted scalar of it (control characters escaped)
std::string QuotedYaml(const std::string& text);
const char* PositionPolicyName(PositionPolicy policy);

// (task name) => the config a learner gets when it gives none (`armenv serve --task reach`
// with no --config; docs/action_modes.md): the defaults with that task, and the settings the
// task recommends (its TaskDef::recommend; reach: 25 Hz control, Fetch's and panda-gym's rate,
// 250-step episodes, gravity compensation under the position PID, contact-free targets,
// success at 0.05 m ending the episode with a reward of 10, the progress term at weight 20,
// gamma 0.99). With `reward` "sparse" or "dense" (a goal task's task.reward, task.h GoalReward)
// the task's recommendation for that goal reward (reach: Fetch's, 50-step episodes, no shaping).
// Throws std::invalid_argument for a name no task has, an unknown reward, or sparse / dense for
// a task that is not a goal task.
[[nodiscard]] EnvConfig RecommendedConfig(const std::string& task,
                                          const std::string& reward = "task");

// (YAML text, source name) => config; keys absent from the text keep their defaults.
// Throws std::invalid_argument naming source, line and key for unknown keys or bad values; the
// task's own keys are checked by the task (a key of another task names that task).
[[nodiscard]] EnvConfig ParseEnvConfigYaml(const std::string& text,
                                           const std::string& source = "config");
[[nodiscard]] EnvConfig LoadEnvConfigFile(const std::string& path);

// (config) => YAML text that ParseEnvConfigYaml reads back to the same values
[[nodiscard]] std::string WriteEnvConfigYaml(const EnvConfig& config);

}  // namespace armenv::sim
