#include "env/net/sim_backend.h"

#include <cmath>
#include <string>

#include "env/net/protocol.h"

namespace armenv::net {
namespace {

// (model, numeric name) => its first value, or `fallback` when the model has no such numeric
double CustomNumeric(const mjModel* m, const std::string& name, double fallback) {
  const int id = mj_name2id(m, mjOBJ_NUMERIC, name.c_str());
  if (id < 0 || m->numeric_size[id] < 1) return fallback;
  return m->numeric_data[m->numeric_adr[id]];
}

}  // namespace

double ModelPublishRate(const mjModel* m) { return CustomNumeric(m, "armenv_publish_rate", 0.0); }

SimBackend::SimBackend(std::shared_ptr<const sim::ArmModel> model, int num_envs, int num_threads,
                       uint64_t base_seed)
    : model_(std::move(model)), batch_(model_, num_envs, num_threads), base_seed_(base_seed) {
  batch_.Seed(base_seed_);
  const mjModel* m = model_->mj();
  const sim::EnvConfig& config = model_->config();
  spec_.model_name = m->names;  // the model name is the first entry of mjModel.names
  spec_.task = model_->task().name();
  // a goal task's goals (Task::goal), the reward kind "task" for any other
  const sim::GoalDecl goal = model_->task().goal();
  spec_.goal_achieved_field = goal.achieved;
  spec_.goal_desired_field = goal.achieved.empty() ? "" : goal.desired;
  spec_.goal_reward = sim::GoalRewardName(goal.reward);
  spec_.goal_threshold = goal.achieved.empty() ? 0.0 : goal.threshold;
  spec_.goal_terminates = !goal.achieved.empty() && goal.terminates;
  spec_.num_envs = num_envs;
  spec_.physics_timestep = config.timestep;
  spec_.control_timestep = config.control_period;
  spec_.max_episode_steps = config.max_episode_steps;
  for (const sim::ActuatedJoint& j : model_->joints()) {
    spec_.joint_names.push_back(j.name);
    spec_.position_limited.push_back(j.limited ? 1 : 0);
    spec_.position_lower.push_back(j.limited ? j.range[0] : -INFINITY);
    spec_.position_upper.push_back(j.limited ? j.range[1] : INFINITY);
    spec_.velocity_limit.push_back(CustomNumeric(m, "armenv_velocity_limit_" + j.name, 0.0));
    spec_.effort_limit.push_back(std::max(std::fabs(j.effort_low), std::fabs(j.effort_high)));
  }
  // the modes the model offers (the wire's mode number is the ActionMode)
  for (ActionMode mode : model_->offered_modes()) {
    const sim::ActionSpec& a = model_->action_spec(mode);
    spec_.modes.push_back({static_cast<int8_t>(mode), ActionModeName(mode), a.low, a.high, a.unit});
  }
  spec_.action_dim = model_->nu();
  const sim::CartesianConstants& c = model_->cartesian();
  spec_.ee_step = c.ee_step;
  spec_.ee_rot_step = c.ee_rot_step;
  for (int i = 0; i < 3; ++i) {
    spec_.workspace_low[i] = c.workspace_low[i];
    spec_.workspace_high[i] = c.workspace_high[i];
  }
  // the observation as the model declares it
  spec_.observation = model_->observation_spec();
  spec_.obs_dim = spec_.observation.size;
  // the reset options as the model declares them (its task's, its joints', its objects')
  spec_.reset_options = model_->reset_option_spec();
}

void SimBackend::Reset(const std::vector<int32_t>& env_ids, const std::vector<int64_t>* seeds,
                       const ResetOptionValues& options, FlatBatchReply* out) {
  const int n = static_cast<int>(env_ids.size());
  const mjModel* m = model_->mj();
  // options: one ResetOptions shared by every env of the request
  sim::ResetOptions shared;
  int target_given = 0;
  std::vector<double> target(3, 0.0);
  for (const auto& [name, value] : options) {
    if (name == "target_x" || name == "target_y" || name == "target_z") {
      target[name.back() - 'x'] = value;
      ++target_given;
      continue;
    }
    // object_NAME_x, _y, _z, _yaw: an object's pose (every object's, or none)
    const auto& objects = model_->physics().objects;
    for (size_t k = 0; k < objects.size(); ++k) {
      const std::string prefix = "object_" + objects[k].name + "_";
      if (name.rfind(prefix, 0) != 0) continue;
      const std::string axis = name.substr(prefix.size());
      if (shared.objects.empty()) {
        shared.objects.assign(7 * objects.size(), std::nan(""));
        for (size_t i = 0; i < objects.size(); ++i) {
          shared.objects[7 * i + 4] = shared.objects[7 * i + 5] = 0;
        }
      }
      double* pose = shared.objects.data() + 7 * k;
      if (axis == "yaw") {
        pose[3] = std::cos(value / 2);
        pose[6] = std::sin(value / 2);
      } else if (axis.size() == 1) {
        pose[axis[0] - 'x'] = value;
      }
    }
    // q_JOINT: the initial position of one actuated joint
    for (const sim::ActuatedJoint& j : model_->joints()) {
      if (name == "q_" + j.name) {
        if (shared.qpos.empty()) shared.qpos.assign(m->qpos0, m->qpos0 + m->nq);
        shared.qpos[j.qpos_adr] = value;
      }
    }
  }
  if (target_given != 0 && target_given != 3) {
    throw StatusError(StatusCode::kInvalidArgument,
                      "give all of target_x, target_y, target_z or none of them");
  }
  if (target_given == 3) shared.target = target;
  for (double v : shared.objects) {
    if (std::isnan(v)) {
      throw StatusError(StatusCode::kInvalidArgument,
                        "give object_NAME_x, _y, _z and _yaw of every object, or none of them");
    }
  }
  reset_options_.assign(n, shared);

  // seeds: given, or none (every env continues its own stream)
  if (seeds) {
    seeds_.resize(n);
    for (int i = 0; i < n; ++i) seeds_[i] = static_cast<uint64_t>((*seeds)[i]);
  }
  batch_.Reset(env_ids.data(), n, seeds ? seeds_.data() : nullptr, reset_options_.data(),
               out->observation.data());
  for (int i = 0; i < n; ++i) out->step_type[i] = kStepFirst;
}

void SimBackend::Step(const std::vector<int32_t>& env_ids, int8_t mode, ConstSpan<double> actions,
                      FlatBatchReply* out) {
  const int n = static_cast<int>(env_ids.size());
  results_.resize(n);
  // the wire's mode number is the ActionMode; Batch refuses one the model cannot serve
  batch_.Step(env_ids.data(), n, static_cast<ActionMode>(mode), actions.data,
              static_cast<int>(actions.size), results_.data(), out->observation.data());
  for (int i = 0; i < n; ++i) {
    const sim::StepResult& r = results_[i];
    out->reward[i] = r.reward;
    out->terminated[i] = r.terminated;
    out->truncated[i] = r.truncated;
    out->diverged[i] = r.diverged;
    out->step_type[i] = static_cast<int8_t>(r.step_type);
    out->discount[i] = r.discount;
    out->episode_step[i] = batch_.env(env_ids[i]).episode_step();
    out->action_clipped[i] = r.action_clipped;
    out->success[i] = r.success;
  }
}

void SimBackend::Observe(const std::vector<int32_t>& env_ids, FlatBatchReply* out) {
  const int n = static_cast<int>(env_ids.size());
  batch_.Observe(env_ids.data(), n, out->observation.data());
  for (int i = 0; i < n; ++i) {
    const sim::Env& env = batch_.env(env_ids[i]);
    out->episode_step[i] = env.episode_step();
    out->step_type[i] = env.episode_over()        ? kStepLast
                        : env.episode_step() == 0 ? kStepFirst
                                                  : kStepMid;
  }
}

render::Status SimBackend::EnableCamera(const render::RenderOptions& options) {
  std::unique_ptr<render::Camera> camera;
  render::Status s = render::Camera::Create(model_->mj(), options, &camera);
  if (!s.ok()) return s;
  camera_ = std::move(camera);
  spec_.image_width = options.width;
  spec_.image_height = options.height;
  spec_.camera = options.camera;
  return render::Status::Ok();
}

void SimBackend::Image(int32_t env_id, armenv_msgs::image_reply_t* out) {
  if (!camera_) Backend::Image(env_id, out);  // throws FAILED_PRECONDITION
  const sim::Env& env = batch_.env(env_id);
  const int w = camera_->width(), h = camera_->height();
  out->env_id = env_id;
  out->episode_step = env.episode_step();
  out->sim_time = env.data()->time;
  out->width = w;
  out->height = h;
  out->channels = 3;
  out->num_bytes = w * h * 3;
  out->pixels.resize(static_cast<size_t>(out->num_bytes));
  // the env keeps its kinematics current after every reset and step (Env::Step runs
  // mj_kinematics), which is what the renderer needs
  const render::Status s = camera_->Observe(env.data(), out->pixels.data());
  if (!s.ok()) {
    throw StatusError(StatusCode::kInternal,
                      "env " + std::to_string(env_id) + ": rendering failed: " + s.message());
  }
}

void SimBackend::JointState(int env_id, double* time, double* position, double* velocity,
                            double* effort) {
  const sim::Env& env = batch_.env(env_id);
  const mjData* d = env.data();
  *time = d->time;
  const auto& joints = model_->joints();
  for (size_t k = 0; k < joints.size(); ++k) {
    position[k] = d->qpos[joints[k].qpos_adr];
    velocity[k] = d->qvel[joints[k].dof_adr];
    effort[k] = env.effort()[k];
  }
}

}  // namespace armenv::net
