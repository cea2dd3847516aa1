// What the LCM server serves: a small interface over a batch of envs addressed by id, so that
// the protocol layer (validation, exactly-once, replies) does not depend on the env core.
// SimBackend (sim_backend.h) implements it on env/sim's batch API.
#pragma once

#include <armenv_msgs/batch_reply_t.hpp>
#include <armenv_msgs/image_reply_t.hpp>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "base/vocab/status.h"
#include "env/net/flat_msgs.h"
#include "env/sim/spec.h"

namespace armenv::net {

// one action mode the backend offers, its length and bounds
struct ModeSpec {
  int8_t id = 0;             // base/vocab's ActionMode as on the wire (step_request_t::MODE_*)
  std::string name;          // "torque", "position", ..., "ee_delta_pos", ...
  std::vector<double> low;   // lower bound (the mode's length: num_joints, 3 or 6)
  std::vector<double> high;  // upper bound (the mode's length)
  std::string unit;          // what a value means ("rad|m", "1 = ee_step m", ...)
  int size() const { return static_cast<int>(low.size()); }
};

// the env a backend serves, as declared: the document spec_reply_t carries
// (env/net/spec_document.h writes and reads it; the server adds its name, hash and limits); the
// observation and the reset options are the env's declared spec itself (env/sim/spec.h)
struct EnvSpec {
  std::string model_name;
  std::string task;
  int num_envs = 0;                      // the reply's, not the document's
  double physics_timestep = 0;           // s
  double control_timestep = 0;           // s
  int max_episode_steps = 0;             // 0 = never truncated (SimBackend: the config's, >= 1)
  std::vector<std::string> joint_names;  // (num_joints)
  std::vector<int8_t> position_limited;  // (num_joints)
  std::vector<double> position_lower;    // rad or m (num_joints)
  std::vector<double> position_upper;    // rad or m (num_joints)
  std::vector<double> velocity_limit;    // rad/s or m/s, 0 = none (num_joints)
  std::vector<double> effort_limit;      // N·m or N (num_joints)
  std::vector<ModeSpec> modes;
  int action_dim = 0;  // the joint modes' length (num_joints, derived); each mode's ModeSpec::size
  // the Cartesian modes' scales: m and rad per env step at |a| = 1, the ee_pos box (m)
  double ee_step = 0;
  double ee_rot_step = 0;
  double workspace_low[3] = {0, 0, 0};
  double workspace_high[3] = {0, 0, 0};
  // (wire mode) => its spec, or nullptr when the backend does not offer it
  const ModeSpec* FindMode(int8_t id) const {
    for (const ModeSpec& m : modes) {
      if (m.id == id) return &m;
    }
    return nullptr;
  }
  int obs_dim = 0;                   // observation.size (derived)
  sim::ObservationSpec observation;  // fields with offsets, sizes, bounds (obs_dim in all)
  // the options Reset accepts, each with its unit and accepted range (as declared:
  // sim::ArmModel::reset_option_spec)
  std::vector<sim::OptionDecl> reset_options;
  // (option name) => its declaration, or nullptr
  const sim::OptionDecl* FindResetOption(const std::string& name) const {
    for (const sim::OptionDecl& o : reset_options) {
      if (o.name == name) return &o;
    }
    return nullptr;
  }
  // camera images: 0 x 0 without a camera; RGB, 3 bytes per pixel
  int image_width = 0;
  int image_height = 0;
  std::string camera;  // the camera's name, "" without one
  // a goal task's goals (sim::Task::goal): the observation fields of the achieved and the
  // desired goal ("" both for a task that is not a goal task), the reward kind ("task",
  // "sparse", "dense"), the success threshold on their distance (m) and whether success ends
  // the episode
  std::string goal_achieved_field;
  std::string goal_desired_field;
  std::string goal_reward = "task";
  double goal_threshold = 0;
  bool goal_terminates = false;
};

// a reset request's options as the wire names them (name, value), in request order; SimBackend
// maps them onto sim::ResetOptions
using ResetOptionValues = std::vector<std::pair<std::string, double>>;

// a read-only view of `size` contiguous values (C++17 has no std::span)
template <class T>
struct ConstSpan {
  const T* data = nullptr;
  size_t size = 0;
  const T& operator[](size_t i) const { return data[i]; }
  const T* begin() const { return data; }
  const T* end() const { return data + size; }
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual const EnvSpec& spec() const = 0;

  // Before each call the server has checked only the wire: at least one and at most
  // max_envs_per_request env ids, one seed per env (or none), option names in
  // spec().reset_options, each once, with finite values inside their ranges, actions of their
  // mode's length. The backend is the validating layer for the rest (SimBackend: sim::Batch and
  // sim::Env): env ids in range and distinct, a mode it offers, finite actions, step only on envs
  // that were reset; it throws StatusError with the code the reply carries (std::invalid_argument
  // counts as INVALID_ARGUMENT) and then has changed no env. `out` arrives with
  // num_envs/obs_dim/env_ids set and every per-env array sized, its observation flat (num_envs x
  // obs_dim); the backend fills row i (out->row(i)) for env_ids[i] in place, all of it finite.

  // (env ids, seeds or null, options) => envs reset, first observations in out
  virtual void Reset(const std::vector<int32_t>& env_ids, const std::vector<int64_t>* seeds,
                     const ResetOptionValues& options, FlatBatchReply* out) = 0;
  // (env ids, mode, actions (n x action_dim, flat, as decoded from the request)) => one
  // control period stepped, results in out
  virtual void Step(const std::vector<int32_t>& env_ids, int8_t mode, ConstSpan<double> actions,
                    FlatBatchReply* out) = 0;
  // (env ids) => current observations in out (reward 0, step_type as of the last step)
  virtual void Observe(const std::vector<int32_t>& env_ids, FlatBatchReply* out) = 0;
  // (env id in range) => out's env_id, episode_step, sim_time, width, height, channels,
  // num_bytes and pixels set to the env's current image. Any time, before a reset too; changes
  // no env. The default (a backend without a camera) throws FAILED_PRECONDITION; a rendering
  // failure throws StatusError(kInternal) and the server stays up.
  virtual void Image(int32_t env_id, armenv_msgs::image_reply_t* out) {
    (void)env_id;
    (void)out;
    throw StatusError(StatusCode::kFailedPrecondition,
                      "this server has no camera (start it with --camera-size WxH)");
  }
  // (env id) => sim time (s), joint positions, velocities and efforts (num_joints each)
  virtual void JointState(int env_id, double* time, double* position, double* velocity,
                          double* effort) = 0;
};

}  // namespace armenv::net
