#include "env/sim/rollout.h"

#include <hdf5.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

namespace armenv::sim {

namespace {

// one HDF5 handle, closed with the right function
class H5Handle {
 public:
  H5Handle(hid_t id, herr_t (*close)(hid_t), const std::string& what) : id_(id), close_(close) {
    if (id < 0) throw std::runtime_error("HDF5: cannot " + what);
  }
  ~H5Handle() {
    if (id_ >= 0) close_(id_);
  }
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  hid_t get() const { return id_; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

void Check(herr_t rc, const std::string& what) {
  if (rc < 0) throw std::runtime_error("HDF5: cannot " + what);
}

void StringAttribute(hid_t obj, const char* name, const std::string& value) {
  H5Handle type(H5Tcopy(H5T_C_S1), H5Tclose, "make a string type");
  Check(H5Tset_size(type.get(), H5T_VARIABLE), "size a string type");
  Check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "set UTF-8");
  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "make a scalar space");
  H5Handle attr(H5Acreate2(obj, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                std::string("create attribute ") + name);
  const char* text = value.c_str();
  Check(H5Awrite(attr.get(), type.get(), &text), std::string("write attribute ") + name);
}

template <typename T>
void ScalarAttribute(hid_t obj, const char* name, hid_t type, T value) {
  H5Handle space(H5Screate(H5S_SCALAR), H5Sclose, "make a scalar space");
  H5Handle attr(H5Acreate2(obj, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                std::string("create attribute ") + name);
  Check(H5Awrite(attr.get(), type, &value), std::string("write attribute ") + name);
}

// (group, name, memory type, file type, data, rows, cols (0 = 1-D)) => dataset written
void Dataset(hid_t group, const char* name, hid_t mem_type, hid_t file_type, const void* data,
             hsize_t rows, hsize_t cols) {
  const hsize_t dims[2] = {rows, cols};
  H5Handle space(H5Screate_simple(cols ? 2 : 1, dims, nullptr), H5Sclose, "make a data space");
  H5Handle set(
      H5Dcreate2(group, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose, std::string("create dataset ") + name);
  if (rows > 0) {
    Check(H5Dwrite(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
          std::string("write dataset ") + name);
  }
}

// one episode's data, gathered while it runs
struct EpisodeBuffer {
  int index = -1;  // episode index, -1 = this env is idle
  uint64_t seed = 0;
  std::mt19937_64 rng;
  std::vector<double> observations, actions, rewards;
  std::vector<uint8_t> terminated, truncated, diverged;
};

double Uniform01(std::mt19937_64* rng) { return static_cast<double>((*rng)() >> 11) * 0x1.0p-53; }

}  // namespace

const char* RolloutPolicyName(RolloutPolicy policy) {
  switch (policy) {
    case RolloutPolicy::kZero:
      return "zero";
    case RolloutPolicy::kPidSteps:
      return "pid-steps";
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

RolloutSummary RunRollout(std::shared_ptr<const ArmModel> arm, const RolloutOptions& o) {
  if (o.envs < 1 || o.episodes < 1 || o.threads < 1) {
    throw std::invalid_argument("rollout: envs, episodes and threads must be >= 1");
  }
  const ActionMode mode =
      o.policy == RolloutPolicy::kPidSteps ? ActionMode::kPosition : ActionMode::kTorque;
  if (o.policy == RolloutPolicy::kPidSteps) {
    if (arm->config().task.kind != TaskKind::kTrack) {
      throw std::invalid_argument("rollout: policy pid-steps needs the track task");
    }
    if (!arm->has_gains()) {
      throw std::invalid_argument(
          "rollout: policy pid-steps needs PID gains (--controllers or MJCF numerics)");
    }
  }
  const int envs = std::min(o.envs, o.episodes);
  Batch batch(arm, envs, o.threads);
  const int nu = batch.action_size();
  const int obs_size = batch.observation_size();
  const ObservationField* target_field = arm->observation_spec().Find("target");
  const ActionSpec& spec = arm->action_spec(mode);

  // the output file and its root attributes
  std::unique_ptr<H5Handle> file;
  if (!o.out.empty()) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    file = std::make_unique<H5Handle>(
        H5Fcreate(o.out.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
        "create " + o.out);
    std::string fields;
    for (const auto& f : arm->observation_spec().fields) {
      fields += (fields.empty() ? "" : ",") + f.name + ":" + std::to_string(f.offset) + ":" +
                std::to_string(f.size);
    }
    const hid_t root = file->get();
    StringAttribute(root, "model_hash", arm->model_hash());
    StringAttribute(root, "config", WriteEnvConfigYaml(arm->config()));
    ScalarAttribute<uint64_t>(root, "seed", H5T_NATIVE_UINT64, o.seed);
    StringAttribute(root, "policy", RolloutPolicyName(o.policy));
    StringAttribute(root, "action_mode", ActionModeName(mode));
    StringAttribute(root, "model", o.model_path);
    StringAttribute(root, "controllers", o.controllers_path);
    StringAttribute(root, "observation_fields", fields);
    ScalarAttribute<int64_t>(root, "episodes", H5T_NATIVE_INT64, o.episodes);
  }
  const std::string config_yaml = WriteEnvConfigYaml(arm->config());
  auto write_episode = [&](const EpisodeBuffer& e, int env) {
    if (!file) return;
    char name[32];
    std::snprintf(name, sizeof(name), "episode_%06d", e.index);
    H5Handle g(H5Gcreate2(file->get(), name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
               std::string("create group ") + name + " in " + o.out);
    const hsize_t steps = e.rewards.size();
    Dataset(g.get(), "observations", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, e.observations.data(),
            steps + 1, obs_size);
    Dataset(g.get(), "actions", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, e.actions.data(), steps, nu);
    Dataset(g.get(), "rewards", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, e.rewards.data(), steps, 0);
    Dataset(g.get(), "terminated", H5T_NATIVE_UINT8, H5T_STD_U8LE, e.terminated.data(), steps, 0);
    Dataset(g.get(), "truncated", H5T_NATIVE_UINT8, H5T_STD_U8LE, e.truncated.data(), steps, 0);
    Dataset(g.get(), "diverged", H5T_NATIVE_UINT8, H5T_STD_U8LE, e.diverged.data(), steps, 0);
    ScalarAttribute<uint64_t>(g.get(), "seed", H5T_NATIVE_UINT64, e.seed);
    ScalarAttribute<int64_t>(g.get(), "env", H5T_NATIVE_INT64, env);
    StringAttribute(g.get(), "model_hash", arm->model_hash());
    StringAttribute(g.get(), "config", config_yaml);
  };

  // start episode `index` on env `env`
  std::vector<EpisodeBuffer> slots(envs);
  int next_episode = 0, finished = 0;
  auto start = [&](int env) {
    EpisodeBuffer& e = slots[env];
    e = EpisodeBuffer();
    e.index = next_episode++;
    e.seed = DeriveEnvSeed(o.seed, e.index);
    e.rng.seed(DeriveEnvSeed(o.seed ^ kPolicySeedSalt, e.index));
    e.observations.resize(obs_size);
    batch.Reset(&env, 1, &e.seed, nullptr, e.observations.data());
  };
  for (int i = 0; i < envs; ++i) {
    start(i);
    if (o.observer) o.observer(slots[i].index, batch.env(i));
  }

  RolloutSummary summary;
  std::vector<int> ids;
  std::vector<double> actions, obs;
  std::vector<StepResult> results;
  double seconds = 0;
  while (finished < o.episodes) {
    // the active envs and their actions
    ids.clear();
    actions.clear();
    for (int i = 0; i < envs; ++i) {
      EpisodeBuffer& e = slots[i];
      if (e.index < 0) continue;
      ids.push_back(i);
      const double* last = e.observations.data() + e.observations.size() - obs_size;
      for (int k = 0; k < nu; ++k) {
        double a = 0;
        if (o.policy == RolloutPolicy::kRandom) {
          const double lo = std::isfinite(spec.low[k]) ? spec.low[k] : -1.0;
          const double hi = std::isfinite(spec.high[k]) ? spec.high[k] : 1.0;
          a = lo + (hi - lo) * Uniform01(&e.rng);
        } else if (o.policy == RolloutPolicy::kPidSteps) {
          a = last[target_field->offset + k];
        }
        actions.push_back(a);
      }
    }
    const int n = static_cast<int>(ids.size());
    results.resize(n);
    obs.resize(static_cast<size_t>(n) * obs_size);
    const auto t0 = std::chrono::steady_clock::now();
    batch.Step(ids.data(), n, mode, actions.data(), n * nu, results.data(), obs.data());
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    summary.env_steps += n;

    // record, and hand finished envs the next episode
    for (int r = 0; r < n; ++r) {
      EpisodeBuffer& e = slots[ids[r]];
      const StepResult& res = results[r];
      e.actions.insert(e.actions.end(), actions.begin() + r * nu, actions.begin() + (r + 1) * nu);
      e.observations.insert(e.observations.end(), obs.begin() + r * obs_size,
                            obs.begin() + (r + 1) * obs_size);
      e.rewards.push_back(res.reward);
      e.terminated.push_back(res.terminated);
      e.truncated.push_back(res.truncated);
      e.diverged.push_back(res.diverged);
      if (o.observer) o.observer(e.index, batch.env(ids[r]));
      if (res.step_type != StepType::kLast) continue;
      write_episode(e, ids[r]);
      ++finished;
      if (o.progress) o.progress(finished, o.episodes);
      if (next_episode < o.episodes) {
        const auto t1 = std::chrono::steady_clock::now();
        start(ids[r]);
        seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
        if (o.observer) o.observer(e.index, batch.env(ids[r]));
      } else {
        e.index = -1;
      }
    }
  }
  if (file) Check(H5Fflush(file->get(), H5F_SCOPE_GLOBAL), "flush " + o.out);
  summary.episodes = finished;
  summary.physics_steps = summary.env_steps * arm->substeps();
  summary.seconds = seconds;
  return summary;
}

}  // namespace armenv::sim
