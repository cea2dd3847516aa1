#include "env/sim/rollout.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include "env/render/camera.h"

namespace armenv::sim {

namespace {

// the reach target in camera images: a red sphere of the task's success radius, at least this
// many pixels in radius at the distance of the framed view
constexpr double kTargetMarkerPixels = 2.5;

// one episode's data, gathered while it runs
struct EpisodeBuffer {
  EpisodeData data;                     // data.index == -1: this env is idle
  std::unique_ptr<BuiltinActor> actor;  // the built-in policy of the episode (not for external)
};

BuiltinPolicy BuiltinOf(RolloutPolicy policy) {
  return policy == RolloutPolicy::kZero       ? BuiltinPolicy::kZero
         : policy == RolloutPolicy::kPidSteps ? BuiltinPolicy::kPidSteps
                                              : BuiltinPolicy::kRandom;
}

}  // namespace

const char* RolloutPolicyName(RolloutPolicy policy) {
  switch (policy) {
    case RolloutPolicy::kZero:
      return "zero";
    case RolloutPolicy::kPidSteps:
      return "pid-steps";
    case RolloutPolicy::kExternal:
      return "external";
    default:
      return "random";
  }
}

std::vector<TrackStep> DefaultStepSequence(const ArmModel& arm) {
  const int nu = arm.nu();
  // joint 4 first (the paper's Chart 4), then the others in order
  std::vector<int> order;
  if (nu >= 4) order.push_back(3);
  for (int k = 0; k < nu; ++k) {
    if (k != 3 || nu < 4) order.push_back(k);
  }
  std::vector<double> q(nu);
  const mjModel* m = arm.mj();
  for (int k = 0; k < nu; ++k) q[k] = m->qpos0[arm.joints()[k].qpos_adr];
  std::vector<TrackStep> steps;
  for (size_t s = 0; s < order.size(); ++s) {
    const ActuatedJoint& j = arm.joints()[order[s]];
    double v = q[order[s]] + (j.slide ? 0.05 : 0.5);
    if (j.limited) v = std::min(std::max(v, j.range[0]), j.range[1]);
    q[order[s]] = v;
    steps.push_back({0.5 + 1.5 * static_cast<double>(s), q});
  }
  return steps;
}

bool GoalMarker(const ArmModel& arm, const Env& env, double pos[3], double* radius) {
  // the same goal as the camera images draw (RunRollout's record_extras)
  if (arm.config().task.name == "reach" && arm.target_size() == 3) {
    std::copy(env.target(), env.target() + 3, pos);
    *radius = arm.task().success_threshold();
    return true;
  }
  const GoalDecl goal = arm.task().goal();
  const ObservationField* field =
      goal.size == 3 ? arm.observation_spec().Find(goal.desired) : nullptr;
  if (!field) return false;
  const std::vector<double> observed = env.Observe();
  std::copy(observed.begin() + field->offset, observed.begin() + field->offset + 3, pos);
  *radius = goal.threshold;
  return true;
}

RolloutSummary RunRollout(std::shared_ptr<const ArmModel> arm, const RolloutOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  const auto t_start = Clock::now();
  if (o.envs < 1 || o.episodes < 1 || o.threads < 1) {
    throw std::invalid_argument("rollout: envs, episodes and threads must be >= 1");
  }
  if (o.shard_count < 1 || o.shard_index < 0 || o.shard_index >= o.shard_count) {
    throw std::invalid_argument("rollout: shard must be I/N with 0 <= I < N, got " +
                                std::to_string(o.shard_index) + "/" +
                                std::to_string(o.shard_count));
  }
  if (o.policy == RolloutPolicy::kExternal && !o.external) {
    throw std::invalid_argument("rollout: an external policy needs RolloutOptions::external");
  }
  const ActionMode mode = o.policy == RolloutPolicy::kExternal   ? o.external->mode()
                          : o.policy == RolloutPolicy::kPidSteps ? ActionMode::kPosition
                                                                 : ActionMode::kTorque;
  if (o.policy == RolloutPolicy::kPidSteps) {
    if (arm->config().task.name != "track") {
      throw std::invalid_argument("rollout: policy pid-steps needs the track task");
    }
  }
  if (mode == ActionMode::kPosition && !arm->has_gains()) {
    throw std::invalid_argument("rollout: position actions (" +
                                std::string(RolloutPolicyName(o.policy)) +
                                ") need PID gains (--controllers or MJCF numerics)");
  }
  // this shard's episodes: j = shard_index, shard_index + shard_count, ...
  std::vector<int> mine;
  for (int j = o.shard_index; j < o.episodes; j += o.shard_count) mine.push_back(j);
  if (mine.empty()) {
    throw std::invalid_argument("rollout: shard " + std::to_string(o.shard_index) + "/" +
                                std::to_string(o.shard_count) + " runs no episode of " +
                                std::to_string(o.episodes) + " (shard I runs I, I+N, ...)");
  }
  const int total = static_cast<int>(mine.size());
  const bool camera = o.camera_width > 0 || o.camera_height > 0;
  if (camera) {
    if (o.camera_width < 1 || o.camera_height < 1 || o.camera_width > kMaxDatasetImageSide ||
        o.camera_height > kMaxDatasetImageSide) {
      throw std::invalid_argument("rollout: camera images must be 1.." +
                                  std::to_string(kMaxDatasetImageSide) + " pixels a side, got " +
                                  std::to_string(o.camera_width) + "x" +
                                  std::to_string(o.camera_height));
    }
    const double buffered = 3.0 * o.camera_width * o.camera_height *
                            (arm->config().max_episode_steps + 1.0) *
                            std::min(o.envs, std::max(total, 1));
    if (buffered > kMaxImageBufferBytes) {
      throw std::invalid_argument(
          "rollout: the camera images of " + std::to_string(std::min(o.envs, total)) +
          " episodes of up to " + std::to_string(arm->config().max_episode_steps) +
          " steps would need " + std::to_string(static_cast<int64_t>(buffered / (1 << 20))) +
          " MiB in memory, more than the limit of " +
          std::to_string(static_cast<int64_t>(kMaxImageBufferBytes / (1 << 20))) +
          " MiB: use fewer --envs, smaller images or shorter episodes");
    }
  }
  if (o.gzip_level < -1 || o.gzip_level > 9) {
    throw std::invalid_argument("rollout: gzip level must be -1 (none) or 0..9, got " +
                                std::to_string(o.gzip_level));
  }
  RolloutSummary summary;
  const int envs = std::max(1, std::min(o.envs, total));
  Batch batch(arm, envs, o.threads);
  // the action length of the rollout's mode (the joints for the joint modes, 3 or 6 for the
  // Cartesian ones)
  const int nu = arm->action_spec(mode).size;
  const int obs_size = batch.observation_size();
  const int nq = arm->nq(), nv = arm->mj()->nv;
  const ObservationField* target_field = arm->observation_spec().Find("target");
  const ActionSpec& spec = arm->action_spec(mode);
  // the goal drawn on the camera, a sphere of the success threshold: reach's target, or a goal
  // task's desired goal when it is a position (3 values: push's and pick_place's goal, as
  // observed)
  const bool reach = arm->config().task.name == "reach" && arm->target_size() == 3;
  const GoalDecl goal = arm->task().goal();
  const ObservationField* goal_field =
      !reach && goal.size == 3 ? arm->observation_spec().Find(goal.desired) : nullptr;
  const bool draw_goal = reach || goal_field != nullptr;

  // the camera: the observation view ("reach"), the reach target drawn on it
  std::unique_ptr<render::Camera> renderer;
  if (camera) {
    const render::Status s = render::Camera::Create(
        arm->mj(), render::ObservationRenderOptions(o.camera_width, o.camera_height), &renderer);
    if (!s.ok()) throw std::runtime_error("rollout: camera: " + s.message());
  }
  const size_t image_bytes = static_cast<size_t>(o.camera_width) * o.camera_height * 3;
  render::Marker marker;
  if (renderer) {
    const double fovy = arm->mj()->vis.global.fovy * 3.14159265358979323846 / 180;
    const double pixel = 2 * renderer->view().distance * std::tan(fovy / 2) / o.camera_height;
    marker.radius = std::max(goal_field ? goal.threshold : arm->task().success_threshold(),
                             kTargetMarkerPixels * pixel);
  }

  // the dataset
  std::unique_ptr<DatasetWriter> writer;
  if (!o.out.empty()) {
    DatasetInfo info;
    info.format = o.format;
    info.out = o.out;
    info.seed = o.seed;
    info.policy =
        o.policy == RolloutPolicy::kExternal ? o.external->name() : RolloutPolicyName(o.policy);
    info.action_mode = mode;
    info.model_path = o.model_path;
    info.controllers_path = o.controllers_path;
    info.episodes = o.episodes;
    info.shard_index = o.shard_index;
    info.shard_count = o.shard_count;
    info.image_width = camera ? o.camera_width : 0;
    info.image_height = camera ? o.camera_height : 0;
    info.gzip_level = o.gzip_level;
    info.dataset_id = o.dataset_id;
    const auto t0 = Clock::now();
    writer = std::make_unique<DatasetWriter>(arm, info);
    summary.write_seconds += since(t0);
  }

  // (slot) => the env's current observation-time extras recorded: state, image
  std::vector<EpisodeBuffer> slots(envs);
  if (o.policy != RolloutPolicy::kExternal) {
    for (EpisodeBuffer& b : slots) {
      b.actor = std::make_unique<BuiltinActor>(BuiltinOf(o.policy), spec.low.data(),
                                               spec.high.data(), nu);
    }
  }
  auto record_extras = [&](int env) {
    EpisodeData& e = slots[env].data;
    const Env& en = batch.env(env);
    const mjData* d = en.data();
    e.states.push_back(d->time);
    e.states.insert(e.states.end(), d->qpos, d->qpos + nq);
    e.states.insert(e.states.end(), d->qvel, d->qvel + nv);
    if (!renderer) return;
    const auto t0 = Clock::now();
    const size_t at = e.images.size();
    e.images.resize(at + image_bytes);
    // the desired goal as observed now (the last observation recorded; reach: its target)
    if (reach) {
      std::copy(en.target(), en.target() + 3, marker.pos);
    } else if (goal_field) {
      const double* observed = e.observations.data() + e.observations.size() - obs_size;
      std::copy(observed + goal_field->offset, observed + goal_field->offset + 3, marker.pos);
    }
    const render::Status s = renderer->Observe(d, &marker, draw_goal ? 1 : 0, e.images.data() + at);
    if (!s.ok()) throw std::runtime_error("rollout: camera: " + s.message());
    summary.render_seconds += since(t0);
  };

  // start this shard's next episode on env `env`
  int next = 0, finished = 0;
  auto start = [&](int env) {
    EpisodeBuffer& b = slots[env];
    b.data = EpisodeData();
    b.data.index = mine[next++];
    b.data.env = env;
    b.data.seed = DeriveEnvSeed(o.seed, b.data.index);
    if (b.actor) b.actor->Seed(DeriveEnvSeed(o.seed ^ kPolicySeedSalt, b.data.index));
    b.data.observations.resize(obs_size);
    if (camera) b.data.images.reserve(image_bytes * (arm->config().max_episode_steps + 1));
    const auto t0 = Clock::now();
    batch.Reset(&env, 1, &b.data.seed, nullptr, b.data.observations.data());
    summary.seconds += since(t0);
    record_extras(env);
    if (o.observer) o.observer(b.data.index, batch.env(env));
  };
  for (int i = 0; i < envs && next < total; ++i) start(i);
  for (int i = next; i < envs; ++i) slots[i].data.index = -1;

  std::vector<int> ids, episodes, steps;
  std::vector<double> actions, obs, last;
  std::vector<StepResult> results;
  const double max_steps = std::max(1, arm->config().max_episode_steps);
  while (finished < total) {
    // the active envs and their actions
    ids.clear();
    episodes.clear();
    steps.clear();
    last.clear();
    for (int i = 0; i < envs; ++i) {
      const EpisodeData& e = slots[i].data;
      if (e.index < 0) continue;
      ids.push_back(i);
      episodes.push_back(e.index);
      steps.push_back(e.steps());
      last.insert(last.end(), e.observations.end() - obs_size, e.observations.end());
    }
    const int n = static_cast<int>(ids.size());
    actions.assign(static_cast<size_t>(n) * nu, 0.0);
    const auto t_policy = Clock::now();
    if (o.policy == RolloutPolicy::kExternal) {
      o.external->Act(n, episodes.data(), steps.data(), last.data(), actions.data());
    } else {
      // pid-steps follows the track reference of the observation
      for (int r = 0; r < n; ++r) {
        const double* reference =
            o.policy == RolloutPolicy::kPidSteps
                ? last.data() + static_cast<size_t>(r) * obs_size + target_field->offset
                : nullptr;
        slots[ids[r]].actor->Act(steps[r], reference, actions.data() + static_cast<size_t>(r) * nu);
      }
    }
    summary.policy_seconds += since(t_policy);
    results.resize(n);
    obs.resize(static_cast<size_t>(n) * obs_size);
    const auto t0 = Clock::now();
    batch.Step(ids.data(), n, mode, actions.data(), n * nu, results.data(), obs.data());
    summary.seconds += since(t0);
    summary.env_steps += n;

    // record, and hand finished envs the next episode
    double running = 0;
    for (int r = 0; r < n; ++r) {
      EpisodeData& e = slots[ids[r]].data;
      const StepResult& res = results[r];
      e.actions.insert(e.actions.end(), actions.begin() + r * nu, actions.begin() + (r + 1) * nu);
      e.observations.insert(e.observations.end(), obs.begin() + r * obs_size,
                            obs.begin() + (r + 1) * obs_size);
      e.rewards.push_back(res.reward);
      e.terminated.push_back(res.terminated);
      e.truncated.push_back(res.truncated);
      e.diverged.push_back(res.diverged);
      e.success.push_back(res.success);
      record_extras(ids[r]);
      if (o.observer) o.observer(e.index, batch.env(ids[r]));
      if (res.step_type != StepType::kLast) {
        running += std::min(1.0, e.steps() / max_steps);
        continue;
      }
      if (writer) {
        const auto t1 = Clock::now();
        writer->Write(e);
        summary.write_seconds += since(t1);
      }
      ++finished;
      if (next < total) {
        start(ids[r]);
      } else {
        e = EpisodeData();
      }
    }
    if (o.progress) {
      RolloutProgress p;
      p.episodes_done = finished;
      p.episodes_total = total;
      p.env_steps = summary.env_steps;
      p.fraction = total > 0 ? std::min(1.0, (finished + running) / total) : 1.0;
      p.seconds = since(t_start);
      o.progress(p);
    }
  }
  if (writer) {
    const auto t0 = Clock::now();
    writer->Finish();
    summary.write_seconds += since(t0);
  }
  summary.episodes = finished;
  summary.physics_steps = summary.env_steps * arm->substeps();
  summary.total_seconds = since(t_start);
  return summary;
}

}  // namespace armenv::sim
