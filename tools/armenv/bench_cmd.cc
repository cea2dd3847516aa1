// armenv bench: env step overhead against a bare mj_step loop, and batch scaling over threads.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "env/sim/batch.h"
#include "tools/common/command.h"
#include "tools/common/flags.h"

namespace {

using armenv::cli::kExitOk;
namespace sim = armenv::sim;
using Clock = std::chrono::steady_clock;

// () => seconds of CPU time this thread has used (robust against other processes' load)
double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}
double WallSeconds() {
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

// (clock, fn doing `chunk` units per call, seconds) => units per second over >= `seconds`
template <typename Fn>
double Rate(double (*clock)(), double seconds, long long chunk, const Fn& fn) {
  fn();  // warm up
  long long units = 0;
  const double t0 = clock();
  double elapsed = 0;
  do {
    fn();
    units += chunk;
    elapsed = clock() - t0;
  } while (elapsed < seconds);
  return units / elapsed;
}

int RunBench(int argc, char** argv, int first) {
  std::string model_path, controllers_path;
  int threads = 2, envs = 16, repeats = 3;
  double seconds = 0.5;
  bool json = false;
  armenv::cli::FlagParser flags("armenv bench",
                                "armenv bench --model MJCF [--controllers YAML] [--threads T] "
                                "[--envs N] [--seconds S] [--repeats R] --json");
  flags.AddString("model", &model_path, "MJCF file (required)");
  flags.AddString("controllers", &controllers_path, "ros_control YAML with the PID gains");
  flags.AddInt("threads", &threads, "threads of the multi-threaded batch run, default 2");
  flags.AddInt("envs", &envs, "envs in the batch runs, default 16");
  flags.AddDouble("seconds", &seconds, "minimum time per measurement, default 0.5");
  flags.AddInt("repeats", &repeats,
               "measurements per figure (interleaved; the best is kept), "
               "default 3");
  flags.AddBool("json", &json, "print one JSON object (otherwise one line per figure)");
  int rc = kExitOk;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  if (model_path.empty()) return flags.UsageError("--model is required");
  if (threads < 1 || envs < 1 || repeats < 1 || !(seconds > 0)) {
    return flags.UsageError("--threads, --envs, --repeats and --seconds must be positive");
  }

  // the env in position mode when the model has gains (torque otherwise), holding qpos0
  sim::EnvConfig config;
  config.max_episode_steps = 1 << 30;
  auto arm = sim::ArmModel::Load(model_path, controllers_path, config);
  const sim::ActionMode mode =
      arm->has_gains() ? sim::ActionMode::kPosition : sim::ActionMode::kTorque;
  const int nu = arm->nu();
  std::vector<double> action(nu, 0.0);
  for (int k = 0; k < nu; ++k) action[k] = arm->mj()->qpos0[arm->joints()[k].qpos_adr];
  if (mode == sim::ActionMode::kTorque) std::fill(action.begin(), action.end(), 0.0);
  sim::Env env(arm);
  env.Reset(1);
  sim::StepResult result;
  const int env_chunk = 50;  // env steps per timed call
  auto env_run = [&] {
    for (int k = 0; k < env_chunk; ++k) env.Step(mode, action.data(), nu, &result);
  };
  // the bare loop: mj_step on the same model (same timestep), starting each chunk from the env's
  // state with the env's last ctrl held, so both loops simulate the same motion
  armenv::DataPtr raw = armenv::MakeData(arm->mj());
  const int raw_chunk = env_chunk * arm->substeps();
  const mjModel* m = arm->mj();
  auto raw_run = [&] {
    const mjData* e = env.data();
    std::copy(e->qpos, e->qpos + m->nq, raw->qpos);
    std::copy(e->qvel, e->qvel + m->nv, raw->qvel);
    std::copy(e->ctrl, e->ctrl + m->nu, raw->ctrl);
    for (int k = 0; k < raw_chunk; ++k) mj_step(m, raw.get());
  };
  // batches of `envs` envs on 1 and on `threads` threads
  sim::Batch batch1(arm, envs, 1), batch_t(arm, envs, threads);
  batch1.ResetAll(1);
  batch_t.ResetAll(1);
  std::vector<double> actions(static_cast<size_t>(envs) * nu);
  for (int i = 0; i < envs; ++i) std::copy(action.begin(), action.end(), actions.begin() + i * nu);
  std::vector<sim::StepResult> results(envs);
  const int batch_chunk = 5;
  auto batch_run = [&](sim::Batch* b) {
    for (int k = 0; k < batch_chunk; ++k) {
      b->StepAll(mode, actions.data(), results.data(), nullptr);
    }
  };

  // interleaved repeats, best of each; single-thread loops on this thread's CPU time, the
  // batches on wall time (their point is parallelism)
  double env_rate = 0, raw_rate = 0, b1 = 0, bt = 0;
  const long long batch_units = static_cast<long long>(batch_chunk) * envs;
  for (int r = 0; r < repeats; ++r) {
    raw_rate = std::max(raw_rate, Rate(ThreadCpuSeconds, seconds, raw_chunk, raw_run));
    env_rate =
        std::max(env_rate, Rate(ThreadCpuSeconds, seconds, env_chunk, env_run) * arm->substeps());
    b1 = std::max(b1, Rate(WallSeconds, seconds, batch_units, [&] { batch_run(&batch1); }));
    bt = std::max(bt, Rate(WallSeconds, seconds, batch_units, [&] { batch_run(&batch_t); }));
  }

  nlohmann::ordered_json out;
  out["model"] = model_path;
  out["env_mode"] = sim::ActionModeName(mode);
  out["substeps"] = arm->substeps();
  out["envs"] = envs;
  out["threads"] = threads;
  out["env_physics_steps_per_s"] = env_rate;
  out["raw_physics_steps_per_s"] = raw_rate;
  out["env_over_raw"] = env_rate / raw_rate;
  out["batch_env_steps_per_s_1thread"] = b1;
  out["batch_env_steps_per_s_" + std::to_string(threads) + "threads"] = bt;
  out["batch_speedup"] = bt / b1;
  out["clock"] = "env/raw: thread CPU time; batches: wall time";
  if (json) {
    std::printf("%s\n", out.dump().c_str());
  } else {
    for (auto it = out.begin(); it != out.end(); ++it) {
      std::printf("%-32s %s\n", it.key().c_str(), it.value().dump().c_str());
    }
  }
  return kExitOk;
}

}  // namespace

ARMENV_COMMAND("bench", "env step overhead vs a bare mj_step loop, batch scaling over threads",
               RunBench);
