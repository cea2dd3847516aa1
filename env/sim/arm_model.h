// The arm model: everything that is shared and constant across envs (STYLE.md "model/data split").
//
// Built once from an MJCF, optional ros_control gains and an EnvConfig; never mutated afterwards.
// Every Env and every env of a Batch holds a std::shared_ptr<const ArmModel> and its own mjData.
// It is three parts: the compiled physics (ArmPhysics: mjModel, actuated joints, site, timing),
// the controller's default parameters (ControllerParams: gains, gravity feed-forward; an Env may
// replace them) and the Task (reach, track, none or one given by a TaskFactory); the spec
// (observation fields, action bounds) is declared from them once, here.
//
// Requirements on the MJCF (checked, each failure is an std::invalid_argument naming the item):
//   - every joint is a hinge or a slide, or a free joint of an unactuated body (a scene
//     object's, scene.h: 7 qpos and 6 qvel values, after the arm's, so the arm's qpos and qvel
//     addresses are those of the MJCF alone);
//   - every actuator is a plain motor on one joint (joint transmission, no dynamics, fixed gain,
//     no bias); actuators are named after their joint, and action k drives actuator k;
//   - the end-effector site (EnvConfig::site, default "tool") exists.
// Gains come from the controllers YAML when one is given (it must have a controller for every
// actuated joint and none for other joints), else from the MJCF custom numerics
// `armenv_pid_JOINT` = "p i d i_clamp_min i_clamp_max antiwindup" written by urdf2mjcf
// --controllers; else the model has no gains and position mode is refused.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "base/mujoco/mujoco_handles.h"
#include "base/vocab/action_mode.h"
#include "env/sim/action_modes.h"
#include "env/sim/arm_physics.h"
#include "env/sim/controller.h"
#include "env/sim/env_config.h"
#include "env/sim/pid.h"
#include "env/sim/randomize.h"
#include "env/sim/spec.h"
#include "env/sim/task.h"

namespace armenv::sim {

// how an action is interpreted, chosen per step request: base/vocab's ActionMode, numbered as
// on the wire
using armenv::ActionMode;
using armenv::ActionModeName;
using armenv::IsNormalizedMode;
using armenv::IsPositionMode;

// the observation's layout, fields in this order:
//   qpos (nq), qvel (nv), effort (nu, the ctrl applied at the last substep, after clamping),
//   pid_error (nu, the PID error at the last substep; 0 in torque mode), ee_pos (3, world frame,
//   the end-effector site), the task's fields (each built-in task: target; reach: 3, the target
//   point; track: nu, the joint reference at the current time; none: 0), time (1, s since
//   reset), episode_step (1, steps since reset)

// a mode's action layout (ActionSpec) and definition (ActionModeDef) are the mode registry's
// (action_modes.h)

// slack added around joint ranges in the qpos/pid_error bounds: MuJoCo's joint limits are soft
// constraints, so qpos can pass the range under large efforts (random full-range torques on the
// test arm passed it by up to 0.26 rad over 80 seeded runs of SimEnv.RandomPolicy...; 0.2 was
// too little)
inline constexpr double kJointRangeSlack = 0.5;

class ArmModel {
 public:
  // (MJCF path, controllers YAML path or "", config) => model. Throws std::invalid_argument,
  // MujocoError or ControllersError naming the file and the offending element.
  [[nodiscard]] static std::shared_ptr<const ArmModel> Load(const std::string& mjcf_path,
                                                            const std::string& controllers_path,
                                                            const EnvConfig& config);

  // the same with MuJoCo's mjtDisableBit flags `mj_disable` (e.g. mjDSBL_CONTACT) added to the
  // model's opt.disableflags: `armenv bench`'s contact-free floor. The flags enter the model hash.
  [[nodiscard]] static std::shared_ptr<const ArmModel> LoadWithDisabled(
      const std::string& mjcf_path, const std::string& controllers_path, const EnvConfig& config,
      int mj_disable);

  // (MJCF text, controllers YAML text or "", config) => model, nothing read from disk except a
  // track trajectory file named by the config.
  [[nodiscard]] static std::shared_ptr<const ArmModel> FromStrings(
      const std::string& mjcf_xml, const std::string& controllers_yaml, const EnvConfig& config,
      const std::string& mjcf_name = "model.xml",
      const std::string& controllers_name = "controllers.yaml");

  // the same with the task made by `make_task` from config.task and the physics instead of
  // the registered task config.task.name names (docs/env.md "Adding a task")
  [[nodiscard]] static std::shared_ptr<const ArmModel> FromStringsWithTask(
      const std::string& mjcf_xml, const std::string& controllers_yaml, const EnvConfig& config,
      const TaskFactory& make_task, const std::string& mjcf_name = "model.xml",
      const std::string& controllers_name = "controllers.yaml");

  ArmModel(const ArmModel&) = delete;
  ArmModel& operator=(const ArmModel&) = delete;

  // the three parts
  const ArmPhysics& physics() const { return physics_; }
  const ControllerParams& controller() const { return controller_; }
  const Task& task() const { return *task_; }
  // values of the task's StateFields (after its target in the observation)
  int task_state_size() const { return task_state_size_; }

  const mjModel* mj() const { return physics_.mj(); }
  const EnvConfig& config() const { return config_; }
  int nq() const { return mj()->nq; }
  int nv() const { return mj()->nv; }
  int nu() const { return mj()->nu; }
  // physics substeps per env step (control_period / timestep)
  int substeps() const { return physics_.substeps; }
  int site_id() const { return physics_.site_id; }
  // actuated joints in actuator order (nu)
  const std::vector<ActuatedJoint>& joints() const { return physics_.joints; }
  // whether every actuated joint has PID gains (position mode is possible)
  bool has_gains() const { return !controller_.gains.empty(); }
  // where the gains came from: "controllers YAML FILE", "MJCF numerics", or "none"
  const std::string& gains_source() const { return gains_source_; }
  const ObservationSpec& observation_spec() const { return obs_spec_; }
  // the options a reset accepts, each with its unit and range: the task's target
  // (Task::ResetOptionFields), then each actuated joint's initial position q_<joint> (its range;
  // an unlimited hinge one turn either way, rad, an unlimited slide 1 km), then each scene
  // object's pose object_<body>_x, _y, _z (the workspace box, m) and _yaw (rad)
  const std::vector<OptionDecl>& reset_option_spec() const { return reset_options_; }
  // (mode) => its declared spec: length, names, bounds, unit (the torque spec for a number
  // that is no mode)
  const ActionSpec& action_spec(ActionMode mode) const {
    const int id = static_cast<int>(mode);
    return id >= 1 && id <= kMaxActionMode && IsKnownActionMode(mode)
               ? mode_specs_[id]
               : mode_specs_[static_cast<int>(ActionMode::kTorque)];
  }
  // the modes this model offers, in the registry's order: each whose ActionModeDef::Unavailable
  // is empty (torque always; position modes and IK modes with gains; normalized_torque and the
  // OSC modes with finite effort limits; the 6-value modes with >= 6 joints)
  const std::vector<ActionMode>& offered_modes() const { return offered_modes_; }
  // (mode) => "" when offered, else why not (the error a step in it gets)
  const std::string& mode_unavailable(ActionMode mode) const;
  // the Cartesian modes' constants (workspace box, steps, damping, OSC gains)
  const CartesianConstants& cartesian() const { return cartesian_; }
  // whether every actuated joint has finite effort limits (normalized_torque is possible)
  bool effort_limited() const { return physics_.effort_limited; }
  // size of the task target (reach 3, track nu, none 0)
  int target_size() const { return task_->target_size(); }
  // radius around the world origin that bounds every site position, m
  double reach_radius() const { return physics_.reach_radius; }
  // FNV-1a 64 of the MJCF bytes, then the controllers YAML bytes, as 16 hex digits
  const std::string& model_hash() const { return model_hash_; }
  // non-fatal findings while loading (e.g. the controllers YAML's PD warning)
  const std::vector<std::string>& warnings() const { return warnings_; }

  // the randomisation plan of config().randomize (empty: off); its drawn values are the
  // observation's last fields
  const RandomizePlan& randomize_plan() const { return randomize_plan_; }

  // the task's joint reference (nu) at `time` s since reset, given the episode's initial
  // actuated-joint positions `q0` (nu): the track task's reference, `q0` for a task without
  // one. Allocation-free.
  void TrackReference(double time, const double* q0, double* q_ref) const;

 private:
  ArmModel() = default;
  void Build(ModelPtr model, const std::string& controllers_yaml,
             const std::string& controllers_name, const EnvConfig& config,
             const std::string& hash_input, const TaskFactory& make_task);
  void LoadGains(const std::string& controllers_yaml, const std::string& controllers_name);
  void ResolveActuators(const ActuatorConfig& actuators);
  void DeclareSpec();
  // (scene) => physics_.objects and scene_geom resolved from the composed model
  void ResolveScene(const SceneConfig& scene);
  // (scene) => nothing; throws std::invalid_argument naming the file, line and field for an
  // object region outside the workspace, or an object, the table or an obstacle overlapping
  // the arm (at qpos0) or another fixed body at reset
  void CheckScenePlacement(const SceneConfig& scene) const;

  ArmPhysics physics_;
  ControllerParams controller_;
  std::unique_ptr<const Task> task_;
  int task_state_size_ = 0;
  EnvConfig config_;
  RandomizePlan randomize_plan_;
  std::string gains_source_ = "none";
  ObservationSpec obs_spec_;
  std::vector<OptionDecl> reset_options_;
  ActionSpec mode_specs_[kMaxActionMode + 1];         // by ActionMode number
  std::string mode_unavailable_[kMaxActionMode + 1];  // "" = offered
  std::vector<ActionMode> offered_modes_;
  CartesianConstants cartesian_;
  std::string model_hash_;
  std::vector<std::string> warnings_;
};

}  // namespace armenv::sim
