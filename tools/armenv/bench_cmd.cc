// armenv bench: env step overhead against a bare mj_step loop, batch scaling over threads, and
// where a physics step's time goes (MuJoCo's timers) beside a contact-disabled run of the same
// model and actions, the single-env loops interleaved chunk by chunk (ABCABC...).
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/mujoco/collision_prefilter.h"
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

// () => microseconds on the steady clock: MuJoCo's timer source while the breakdown runs
mjtNum TimerMicroseconds() {
  return std::chrono::duration<double, std::micro>(Clock::now().time_since_epoch()).count();
}

// env steps each random target is held (0.5 s at the default 20 ms control period)
constexpr int kRandomHoldSteps = 25;
// random targets drawn, then cycled
constexpr int kRandomTargets = 64;

// (model, mode, policy, seed) => the bench's action sequence: "hold" repeats qpos0 (zero torque
// in torque mode); "random" draws position targets uniformly within the joint ranges (qpos0 +- pi
// for unlimited joints), each held kRandomHoldSteps env steps. Row k is for env step k mod rows.
std::vector<std::vector<double>> PolicyActions(const sim::ArmModel& arm, sim::ActionMode mode,
                                               const std::string& policy, uint64_t seed) {
  const int nu = arm.nu();
  std::vector<double> hold(nu, 0.0);
  if (mode == sim::ActionMode::kPosition) {
    for (int k = 0; k < nu; ++k) hold[k] = arm.mj()->qpos0[arm.joints()[k].qpos_adr];
  }
  if (policy == "hold" || mode == sim::ActionMode::kTorque) return {hold};
  std::mt19937_64 rng(seed);
  const sim::ActionSpec& spec = arm.action_spec(mode);
  std::vector<std::vector<double>> rows;
  for (int t = 0; t < kRandomTargets; ++t) {
    std::vector<double> a(nu);
    for (int k = 0; k < nu; ++k) {
      double low = spec.low[k], high = spec.high[k];
      if (!std::isfinite(low) || !std::isfinite(high)) {
        low = hold[k] - M_PI;
        high = hold[k] + M_PI;
      }
      a[k] = low + (high - low) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
    }
    for (int h = 0; h < kRandomHoldSteps; ++h) rows.push_back(a);
  }
  return rows;
}

// one env of the side-by-side comparison: a model variant, its env and its place in the actions
struct Variant {
  std::string name;
  std::shared_ptr<const sim::ArmModel> arm;
  std::unique_ptr<sim::Env> env;
  bool prefilter = true;  // the collision prefilter (base/mujoco/collision_prefilter.h) on
  long long step = 0;     // env steps taken since the last reset (indexes the action sequence)
};

// where an env's physics steps spend their time, from MuJoCo's timers and the env loop's own
// clock: one sample per env step of each phase, steady-clock microseconds
enum Phase { kCollision, kPositionOther, kVelocity, kConstraint, kMujocoOther, kArmenv, kPhases };
constexpr const char* kPhaseNames[kPhases] = {"collision",         "position_other", "velocity",
                                              "constraint_solver", "mujoco_other",   "armenv_loop"};
struct Breakdown {
  std::vector<double> samples[kPhases];
  double contacts = 0;  // contacts at the last substep of each env step, summed
  long long env_steps = 0;
};

// (variant, actions, env steps, breakdown) => `steps` env steps from a reset with seed 1, one
// sample per phase and env step added. mjcb_time must be set.
void MeasureBreakdown(Variant* v, sim::ActionMode mode,
                      const std::vector<std::vector<double>>& actions, int steps, Breakdown* b) {
  v->env->Reset(1);
  v->step = 0;
  armenv::SetCollisionPrefilter(v->prefilter);
  const mjData* d = v->env->data();
  sim::StepResult result;
  mjtNum before[mjNTIMER];
  for (int k = 0; k < steps; ++k) {
    const std::vector<double>& a = actions[v->step++ % actions.size()];
    for (int t = 0; t < mjNTIMER; ++t) before[t] = d->timer[t].duration;
    const mjtNum t0 = TimerMicroseconds();
    v->env->Step(mode, a.data(), static_cast<int>(a.size()), &result);
    const double wall = TimerMicroseconds() - t0;
    auto spent = [&](int t) { return d->timer[t].duration - before[t]; };
    b->samples[kCollision].push_back(spent(mjTIMER_POS_COLLISION));
    b->samples[kPositionOther].push_back(spent(mjTIMER_POSITION) - spent(mjTIMER_POS_COLLISION));
    b->samples[kVelocity].push_back(spent(mjTIMER_VELOCITY));
    b->samples[kConstraint].push_back(spent(mjTIMER_CONSTRAINT));
    b->samples[kMujocoOther].push_back(spent(mjTIMER_STEP) - spent(mjTIMER_POSITION) -
                                       spent(mjTIMER_VELOCITY) - spent(mjTIMER_CONSTRAINT));
    b->samples[kArmenv].push_back(wall - spent(mjTIMER_STEP));
    b->contacts += d->ncon;
  }
  b->env_steps += steps;
}

// (values) => their median (the mean of the middle two for an even count)
double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// (samples, CPU-time cost of one physics step in us) => the breakdown per physics step: the
// median of each phase over the env steps (an env step is ~0.1 ms, a preemption on a loaded
// machine lands on few of them, so medians survive it where sums do not), as shares of their
// sum, scaled to the CPU-time cost measured without timers (which removes the timers' own cost)
nlohmann::ordered_json BreakdownJson(const Breakdown& b, double step_us) {
  double median[kPhases], sum = 0;
  for (int p = 0; p < kPhases; ++p) sum += median[p] = Median(b.samples[p]);
  nlohmann::ordered_json j;
  for (int p = 0; p < kPhases; ++p) j[kPhaseNames[p]] = median[p] / sum * step_us;
  j["total"] = step_us;
  j["armenv_loop_over_mujoco"] = median[kArmenv] / (sum - median[kArmenv]);
  j["collision_share"] = median[kCollision] / sum;
  j["contacts_per_env_step"] = b.contacts / b.env_steps;
  return j;
}

int RunBench(int argc, char** argv, int first) {
  std::string model_path, controllers_path, compare_path, policy = "hold";
  int threads = 2, envs = 16, repeats = 3, breakdown_steps = 250;
  double seconds = 0.5;
  bool json = false, without_prefilter = false;
  armenv::cli::FlagParser flags("armenv bench",
                                "armenv bench --model MJCF [--controllers YAML] [--compare MJCF] "
                                "[--policy hold|random] [--threads T] [--envs N] [--seconds S] "
                                "[--repeats R] [--breakdown-steps K] [--without-prefilter] --json");
  flags.AddString("model", &model_path, "MJCF file (required)");
  flags.AddString("compare", &compare_path,
                  "a second MJCF of the same arm (e.g. unpruned) measured side by side");
  flags.AddBool("without-prefilter", &without_prefilter,
                "also measure the model with the collision prefilter off, side by side");
  flags.AddString("policy", &policy,
                  "hold (qpos0, default) or random (uniform position targets within the joint "
                  "ranges, each held 25 env steps; position mode only)");
  flags.AddInt("breakdown-steps", &breakdown_steps,
               "env steps per timer breakdown run, default 250");
  flags.AddString("controllers", &controllers_path, "ros_control YAML with the PID gains");
  flags.AddInt("threads", &threads, "threads of the multi-threaded batch run, default 2");
  flags.AddInt("envs", &envs, "envs in the batch runs, default 16");
  flags.AddDouble("seconds", &seconds, "minimum time per measurement, default 0.5");
  flags.AddInt("repeats", &repeats,
               "measurements per figure (single-env loops interleaved chunk by chunk, the "
               "median kept; batches: the best), default 3");
  flags.AddBool("json", &json, "print one JSON object (otherwise one line per figure)");
  int rc = kExitOk;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  if (model_path.empty()) return flags.UsageError("--model is required");
  if (threads < 1 || envs < 1 || repeats < 1 || breakdown_steps < 1 || !(seconds > 0)) {
    return flags.UsageError(
        "--threads, --envs, --repeats, --breakdown-steps and --seconds must be positive");
  }
  if (policy != "hold" && policy != "random") {
    return flags.UsageError("--policy: expected hold or random, got '" + policy + "'");
  }

  // the env in position mode when the model has gains (torque otherwise), holding qpos0
  sim::EnvConfig config;
  config.max_episode_steps = 1 << 30;
  auto arm = sim::ArmModel::Load(model_path, controllers_path, config);
  const sim::ActionMode mode =
      arm->has_gains() ? sim::ActionMode::kPosition : sim::ActionMode::kTorque;
  const int nu = arm->nu();
  const std::vector<std::vector<double>> policy_actions =
      PolicyActions(*arm, mode, policy, /*seed=*/1);
  const std::vector<double>& action = policy_actions.front();

  // side by side: the model, the --compare model, and the model with contacts disabled (the
  // floor), all driven by the same action sequence
  std::vector<Variant> variants;
  variants.push_back({"model", arm, nullptr});
  if (!compare_path.empty()) {
    variants.push_back(
        {"compare", sim::ArmModel::Load(compare_path, controllers_path, config), nullptr});
    if (variants.back().arm->nu() != nu || variants.back().arm->substeps() != arm->substeps()) {
      return flags.UsageError("--compare: expected the same arm as --model (actuators, timing)");
    }
  }
  if (without_prefilter) variants.push_back({"without_prefilter", arm, nullptr, false});
  variants.push_back(
      {"contacts_disabled",
       sim::ArmModel::LoadWithDisabled(model_path, controllers_path, config, mjDSBL_CONTACT),
       nullptr});
  for (Variant& v : variants) {
    v.env = std::make_unique<sim::Env>(v.arm);
    v.env->Reset(1);
  }
  sim::Env& env = *variants.front().env;
  sim::StepResult result;
  const int env_chunk = 50;  // env steps per timed call
  auto variant_run = [&](Variant* v) {
    for (int k = 0; k < env_chunk; ++k) {
      const std::vector<double>& a = policy_actions[v->step++ % policy_actions.size()];
      v->env->Step(mode, a.data(), nu, &result);
    }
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

  // the single-thread loops on this thread's CPU time, interleaved chunk by chunk (raw, model,
  // compare, ..., floor, raw, model, ...) until each has run `seconds`: a load change hits all
  // of them alike. One rate per loop and repeat; the figures are medians over the repeats, the
  // ratios medians of the per-repeat ratios. Loop 0 is the raw loop, loop 1 + i variant i.
  const size_t loops = 1 + variants.size();
  std::vector<std::vector<double>> rates(loops);  // physics steps per second, per repeat
  // the prefilter is set before the clock starts, the chunk alone is timed
  auto prepare_loop = [&](size_t l) {
    armenv::SetCollisionPrefilter(l == 0 || variants[l - 1].prefilter);
  };
  auto run_loop = [&](size_t l) {
    if (l == 0) {
      raw_run();
    } else {
      variant_run(&variants[l - 1]);
    }
  };
  for (size_t l = 0; l < loops; ++l) {  // warm up
    prepare_loop(l);
    run_loop(l);
  }
  for (int r = 0; r < repeats; ++r) {
    std::vector<double> cpu(loops, 0.0);
    long long chunks = 0;
    while (*std::min_element(cpu.begin(), cpu.end()) < seconds) {
      for (size_t l = 0; l < loops; ++l) {
        prepare_loop(l);
        const double t0 = ThreadCpuSeconds();
        run_loop(l);
        cpu[l] += ThreadCpuSeconds() - t0;
      }
      ++chunks;
    }
    // every loop runs env_chunk env steps (raw: as many physics steps) per chunk
    for (size_t l = 0; l < loops; ++l) rates[l].push_back(chunks * raw_chunk / cpu[l]);
  }
  armenv::SetCollisionPrefilter(true);
  // (loop a, loop b) => median over the repeats of rate a / rate b
  auto median_ratio = [&](size_t a, size_t b) {
    std::vector<double> q;
    for (int r = 0; r < repeats; ++r) q.push_back(rates[a][r] / rates[b][r]);
    return Median(q);
  };
  const double raw_rate = Median(rates[0]);
  std::vector<double> variant_rate(variants.size());
  for (size_t i = 0; i < variants.size(); ++i) variant_rate[i] = Median(rates[1 + i]);
  const double env_rate = variant_rate.front();
  const size_t floor_loop = loops - 1;

  // batches on wall time (their point is parallelism), interleaved repeats, best of each
  double b1 = 0, bt = 0;
  const long long batch_units = static_cast<long long>(batch_chunk) * envs;
  for (int r = 0; r < repeats; ++r) {
    b1 = std::max(b1, Rate(WallSeconds, seconds, batch_units, [&] { batch_run(&batch1); }));
    bt = std::max(bt, Rate(WallSeconds, seconds, batch_units, [&] { batch_run(&batch_t); }));
  }

  // the breakdown: MuJoCo's timers on (a steady clock through the process-global mjcb_time,
  // set only here and cleared after), every variant from the same reset and the same actions,
  // interleaved repeats summed
  std::vector<Breakdown> breakdown(variants.size());
  std::vector<double> final_qpos_difference(variants.size(), 0.0);
  mjcb_time = TimerMicroseconds;
  for (int r = 0; r < repeats; ++r) {
    for (size_t i = 0; i < variants.size(); ++i) {
      MeasureBreakdown(&variants[i], mode, policy_actions, breakdown_steps, &breakdown[i]);
    }
    // the same trajectory? the final qpos of each variant against the model's
    const mjData* d0 = variants.front().env->data();
    for (size_t i = 1; i < variants.size(); ++i) {
      const mjData* di = variants[i].env->data();
      for (int q = 0; q < arm->nq(); ++q) {
        final_qpos_difference[i] =
            std::max(final_qpos_difference[i], std::abs(di->qpos[q] - d0->qpos[q]));
      }
    }
  }
  mjcb_time = nullptr;
  armenv::SetCollisionPrefilter(true);

  nlohmann::ordered_json out;
  out["model"] = model_path;
  out["env_mode"] = sim::ActionModeName(mode);
  out["substeps"] = arm->substeps();
  out["envs"] = envs;
  out["threads"] = threads;
  out["env_physics_steps_per_s"] = env_rate;
  out["raw_physics_steps_per_s"] = raw_rate;
  out["env_over_raw"] = median_ratio(1, 0);
  out["batch_env_steps_per_s_1thread"] = b1;
  out["batch_env_steps_per_s_" + std::to_string(threads) + "threads"] = bt;
  out["batch_speedup"] = bt / b1;
  out["policy"] = policy;
  out["env_physics_steps_per_s_contacts_disabled"] = variant_rate.back();
  out["env_step_time_over_contacts_disabled"] = median_ratio(floor_loop, 1);
  std::vector<double> per_repeat;
  for (int r = 0; r < repeats; ++r) per_repeat.push_back(rates[floor_loop][r] / rates[1][r]);
  out["env_step_time_over_contacts_disabled_per_repeat"] = per_repeat;
  for (size_t i = 1; i + 1 < variants.size(); ++i) {
    const std::string& name = variants[i].name;
    if (name == "compare") out["compare"] = compare_path;
    out[name + "_env_physics_steps_per_s"] = variant_rate[i];
    out[name + "_step_time_over_contacts_disabled"] = median_ratio(floor_loop, 1 + i);
    out[name + "_step_time_over_model"] = median_ratio(1, 1 + i);
  }
  nlohmann::ordered_json bd;
  for (size_t i = 0; i < variants.size(); ++i) {
    bd[variants[i].name] = BreakdownJson(breakdown[i], 1e6 / variant_rate[i]);
    bd[variants[i].name]["collision_prefilter"] = variants[i].prefilter;
    if (i > 0) bd[variants[i].name]["final_qpos_max_difference"] = final_qpos_difference[i];
  }
  out["breakdown_us_per_physics_step"] = bd;
  out["breakdown_env_steps"] = breakdown_steps;
  out["clock"] =
      "single-env loops: thread CPU time, interleaved chunk by chunk, medians of the repeats; "
      "batches: wall time, best of the repeats; breakdown: per-env-step medians of MuJoCo's "
      "timers (steady clock via mjcb_time) as shares, scaled to the CPU-time step cost";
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

ARMENV_COMMAND("bench",
               "env step overhead vs a bare mj_step loop, batch scaling, a per-phase breakdown "
               "beside a contact-disabled run",
               RunBench);
