// The arm model: everything that is shared and constant across envs (STYLE.md "model/data split").
//
// Built once from an MJCF, optional ros_control gains and an EnvConfig; never mutated afterwards.
// Every Env and every env of a Batch holds a std::shared_ptr<const ArmModel> and its own mjData.
//
// Requirements on the MJCF (checked, each failure is an std::invalid_argument naming the item):
//   - every joint is a hinge or a slide (nq == nv);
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
#include "env/sim/env_config.h"
#include "env/sim/pid.h"

namespace armenv::sim {

// how an action is interpreted, chosen per step request: base/vocab's ActionMode, numbered as
// on the wire
using armenv::ActionMode;
using armenv::ActionModeName;
using armenv::IsNormalizedMode;
using armenv::IsPositionMode;

// one actuated joint, resolved once
struct ActuatedJoint {
  std::string name;          // joint (and actuator) name
  int joint_id = -1;         // mjModel joint id
  int actuator_id = -1;      // mjModel actuator id (== index in the action vector)
  int qpos_adr = -1;         // index into qpos
  int dof_adr = -1;          // index into qvel
  bool slide = false;        // slide (prismatic) joint; otherwise hinge
  bool limited = false;      // joint has a range
  double range[2] = {0, 0};  // joint range, rad or m (when limited)
  // effort limits of the actuator's ctrl, N·m or N: ctrlrange when ctrllimited, intersected
  // with forcerange / gear when forcelimited; +-inf when unlimited
  double effort_low = 0;
  double effort_high = 0;
  bool has_gains = false;
  PidGains gains;  // valid when has_gains
};

// (joint, current position, target) => the position PID's error under effort_controllers'
// rules: target - position for slides, the shortest angle for unlimited hinges, the shortest
// angle that stays inside the range for limited ones (inline: Env::Step calls it per substep)
inline double JointError(const ActuatedJoint& j, double position, double target) {
  if (j.slide) return target - position;
  if (!j.limited) return ShortestAngularDistance(position, target);
  double error = 0;
  (void)ShortestAngularDistanceWithLargeLimits(position, target, j.range[0], j.range[1], &error);
  return error;
}

// bounds of one named observation field inside the flat observation vector
struct ObservationField {
  std::string name;          // "qpos", "qvel", "effort", "pid_error", "ee_pos", "target", ...
  int offset = 0;            // index of the first value in the observation vector
  int size = 0;              // number of values
  std::vector<double> low;   // (size) lower bounds, -inf when unbounded
  std::vector<double> high;  // (size) upper bounds, +inf when unbounded
  std::string unit;          // "rad|m", "rad/s|m/s", "N·m|N", "m", "s", "steps"
};

// observation layout: one flat vector of doubles, fields in this order:
//   qpos (nq), qvel (nv), effort (nu, the ctrl applied at the last substep, after clamping),
//   pid_error (nu, the PID error at the last substep; 0 in torque mode), ee_pos (3, world frame,
//   the end-effector site), target (reach: 3, the target point; track: nu, the joint reference at
//   the current time; none: 0), time (1, s since reset), episode_step (1, steps since reset)
struct ObservationSpec {
  int size = 0;
  std::vector<ObservationField> fields;
  // the field with this name, or nullptr
  const ObservationField* Find(const std::string& name) const;
};

// action layout for one mode: `size` values, one per actuator, with bounds
struct ActionSpec {
  ActionMode mode = ActionMode::kTorque;
  int size = 0;
  std::vector<std::string> names;  // (size) joint names
  // (size) torque: the effort limits (+-inf when unlimited); position: the joint range, for an
  // unlimited hinge [-pi, pi] (every angle has an equivalent target there: its PID error is the
  // shortest angle), for an unlimited slide +-reach_radius; normalized modes: [-1, 1]. Values
  // outside are clipped (action_clipped) or rejected, as torque_policy / position_policy say.
  std::vector<double> low;
  std::vector<double> high;  // (size)
};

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

  ArmModel(const ArmModel&) = delete;
  ArmModel& operator=(const ArmModel&) = delete;

  const mjModel* mj() const { return model_.get(); }
  const EnvConfig& config() const { return config_; }
  int nq() const { return model_->nq; }
  int nv() const { return model_->nv; }
  int nu() const { return model_->nu; }
  // physics substeps per env step (control_period / timestep)
  int substeps() const { return substeps_; }
  int site_id() const { return site_id_; }
  // actuated joints in actuator order (nu)
  const std::vector<ActuatedJoint>& joints() const { return joints_; }
  // whether every actuated joint has PID gains (position mode is possible)
  bool has_gains() const { return has_gains_; }
  // where the gains came from: "controllers YAML FILE", "MJCF numerics", or "none"
  const std::string& gains_source() const { return gains_source_; }
  const ObservationSpec& observation_spec() const { return obs_spec_; }
  const ActionSpec& action_spec(ActionMode mode) const {
    switch (mode) {
      case ActionMode::kPosition:
        return position_spec_;
      case ActionMode::kNormalizedTorque:
        return normalized_torque_spec_;
      case ActionMode::kNormalizedPosition:
        return normalized_position_spec_;
      default:
        return torque_spec_;
    }
  }
  // whether every actuated joint has finite effort limits (normalized_torque is possible)
  bool effort_limited() const { return effort_limited_; }
  // size of the task target (reach 3, track nu, none 0)
  int target_size() const { return target_size_; }
  // radius around the world origin that bounds every site position, m
  double reach_radius() const { return reach_radius_; }
  // FNV-1a 64 of the MJCF bytes, then the controllers YAML bytes, as 16 hex digits
  const std::string& model_hash() const { return model_hash_; }
  // non-fatal findings while loading (e.g. the controllers YAML's PD warning)
  const std::vector<std::string>& warnings() const { return warnings_; }

  // track task: the joint reference (nu) at `time` s since reset, given the episode's initial
  // actuated-joint positions `q0` (nu, the reference before the first step). Allocation-free.
  void TrackReference(double time, const double* q0, double* q_ref) const;

 private:
  ArmModel() = default;
  void Build(ModelPtr model, const std::string& controllers_yaml,
             const std::string& controllers_name, const EnvConfig& config,
             const std::string& hash_input);

  ModelPtr model_;
  EnvConfig config_;
  int substeps_ = 1;
  int site_id_ = -1;
  std::vector<ActuatedJoint> joints_;
  bool has_gains_ = false;
  std::string gains_source_ = "none";
  ObservationSpec obs_spec_;
  ActionSpec torque_spec_;
  ActionSpec position_spec_;
  ActionSpec normalized_torque_spec_;
  ActionSpec normalized_position_spec_;
  bool effort_limited_ = false;
  int target_size_ = 0;
  double reach_radius_ = 0;
  std::string model_hash_;
  std::vector<std::string> warnings_;
  // track reference samples: times (n) and values (n x nu); from config steps or the file
  std::vector<double> track_times_;
  std::vector<double> track_values_;
  bool track_interpolate_ = false;  // trajectory file: linear; steps: piecewise constant
};

}  // namespace armenv::sim
