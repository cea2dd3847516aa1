// The server's spec reply (spec_reply_t) built once from the backend's EnvSpec, with the hash
// that identifies the env it serves (announce_t, spec_reply_t). The observation part is the
// env's declared spec (sim::ObservationSpec: the model's field table) serialised as it is.
#include "env/net/server.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "env/net/wire.h"

namespace armenv::net {

void Server::BuildSpecReply() {
  const EnvSpec& spec = backend_->spec();
  armenv_msgs::spec_reply_t& r = spec_reply_;
  r.status = kStatusOk;
  r.protocol_version = kProtocolVersion;
  r.server_name = "";
  r.spec_hash = 0;
  r.model_name = spec.model_name;
  r.task = spec.task;
  r.num_envs = spec.num_envs;
  r.max_envs_per_request = max_envs_per_request_;
  r.physics_timestep = spec.physics_timestep;
  r.control_timestep = spec.control_timestep;
  r.max_episode_steps = spec.max_episode_steps;
  r.num_joints = static_cast<int32_t>(spec.joint_names.size());
  r.joint_names = spec.joint_names;
  r.position_limited = spec.position_limited;
  r.position_lower = spec.position_lower;
  r.position_upper = spec.position_upper;
  r.velocity_limit = spec.velocity_limit;
  r.effort_limit = spec.effort_limit;
  // every mode with its own length, bounds and unit; the bounds concatenated in mode order
  r.num_modes = static_cast<int32_t>(spec.modes.size());
  r.mode_ids.clear();
  r.mode_names.clear();
  r.mode_action_dims.clear();
  r.mode_units.clear();
  r.action_low.clear();
  r.action_high.clear();
  for (const ModeSpec& m : spec.modes) {
    r.mode_ids.push_back(m.id);
    r.mode_names.push_back(m.name);
    r.mode_action_dims.push_back(m.size());
    r.mode_units.push_back(m.unit);
    r.action_low.insert(r.action_low.end(), m.low.begin(), m.low.end());
    r.action_high.insert(r.action_high.end(), m.high.begin(), m.high.end());
  }
  r.num_action_bounds = static_cast<int32_t>(r.action_low.size());
  r.ee_step = spec.ee_step;
  r.ee_rot_step = spec.ee_rot_step;
  for (int i = 0; i < 3; ++i) {
    r.workspace_low[i] = spec.workspace_low[i];
    r.workspace_high[i] = spec.workspace_high[i];
  }
  // the declared observation fields, as they are
  const sim::ObservationSpec& obs = spec.observation;
  r.obs_dim = spec.obs_dim;
  r.num_obs_fields = static_cast<int32_t>(obs.fields.size());
  r.obs_field_names.clear();
  r.obs_field_offsets.clear();
  r.obs_field_sizes.clear();
  r.obs_low.clear();
  r.obs_high.clear();
  for (const sim::ObservationField& f : obs.fields) {
    r.obs_field_names.push_back(f.name);
    r.obs_field_offsets.push_back(f.offset);
    r.obs_field_sizes.push_back(f.size);
    r.obs_low.insert(r.obs_low.end(), f.low.begin(), f.low.end());
    r.obs_high.insert(r.obs_high.end(), f.high.begin(), f.high.end());
  }
  r.num_reset_options = static_cast<int32_t>(spec.reset_options.size());
  r.reset_option_names = spec.reset_options;
  r.reset_option_low = spec.reset_option_low;
  r.reset_option_high = spec.reset_option_high;
  if (r.reset_option_low.empty()) r.reset_option_low.assign(spec.reset_options.size(), -INFINITY);
  if (r.reset_option_high.empty()) r.reset_option_high.assign(spec.reset_options.size(), INFINITY);
  r.image_width = spec.image_width;
  r.image_height = spec.image_height;
  r.camera = spec.camera;
  r.goal_achieved_field = spec.goal_achieved_field;
  r.goal_desired_field = spec.goal_desired_field;
  r.goal_reward = spec.goal_reward;
  r.goal_threshold = spec.goal_threshold;
  r.goal_terminates = spec.goal_terminates ? 1 : 0;

  // the arrays must agree with their lengths, or encode() would read out of bounds
  auto check = [](size_t got, int want, const char* what) {
    if (got != static_cast<size_t>(want)) {
      throw std::invalid_argument(std::string("backend spec: ") + what + " has " +
                                  std::to_string(got) + " entries, expected " +
                                  std::to_string(want));
    }
  };
  check(r.position_limited.size(), r.num_joints, "position_limited");
  check(r.position_lower.size(), r.num_joints, "position_lower");
  check(r.position_upper.size(), r.num_joints, "position_upper");
  check(r.velocity_limit.size(), r.num_joints, "velocity_limit");
  check(r.effort_limit.size(), r.num_joints, "effort_limit");
  for (const ModeSpec& m : spec.modes) {
    check(m.high.size(), m.size(), "an action mode's high bound");
    if (m.size() < 1)
      throw std::invalid_argument("backend spec: mode " + m.name + " has no values");
  }
  check(static_cast<size_t>(obs.size), r.obs_dim, "the observation's fields");
  check(r.obs_low.size(), r.obs_dim, "obs_low");
  check(r.obs_high.size(), r.obs_dim, "obs_high");
  check(r.reset_option_low.size(), r.num_reset_options, "reset_option_low");
  check(r.reset_option_high.size(), r.num_reset_options, "reset_option_high");
  // a goal names two observation fields of one size, and a known reward kind
  if (spec.goal_reward != "task" && spec.goal_reward != "sparse" && spec.goal_reward != "dense") {
    throw std::invalid_argument("backend spec: goal reward '" + spec.goal_reward +
                                "' is not task, sparse or dense");
  }
  if (!spec.goal_achieved_field.empty() || !spec.goal_desired_field.empty()) {
    const sim::ObservationField* a = obs.Find(spec.goal_achieved_field);
    const sim::ObservationField* d = obs.Find(spec.goal_desired_field);
    if (!a || !d || a->size != d->size || a->size < 1) {
      throw std::invalid_argument("backend spec: goal fields '" + spec.goal_achieved_field +
                                  "' and '" + spec.goal_desired_field +
                                  "' are not two observation fields of one size");
    }
  } else if (spec.goal_reward != "task") {
    throw std::invalid_argument("backend spec: a " + spec.goal_reward +
                                " goal reward without goal fields");
  }
  if (!(std::isfinite(spec.goal_threshold) && spec.goal_threshold >= 0)) {
    throw std::invalid_argument("backend spec: goal threshold not finite and >= 0");
  }

  // the hash covers the content (not the name), so equal hashes serve the same env
  r.utime = r.client_id = r.request_id = r.incarnation_id = 0;
  r.message = "";
  const std::vector<uint8_t> bytes = Encode(r);
  spec_hash_ = static_cast<int64_t>(Fnv1a64(bytes.data(), static_cast<int64_t>(bytes.size())));
  r.spec_hash = spec_hash_;
  r.server_name = options_.name;
  r.incarnation_id = incarnation_id_;
}

}  // namespace armenv::net
