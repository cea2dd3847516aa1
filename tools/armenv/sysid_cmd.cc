// armenv sysid excite: an excitation trajectory for identification, written as an action file
// (an armenv rollout dataset of the trajectory's position targets) that
// `armenv rollout --policy actions:FILE` plays. Flag parsing and printing only; the work is in
// env/sysid (README "System identification", docs/sysid.md).
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "base/io/output_file.h"
#include "base/io/text_io.h"
#include "base/mujoco/mujoco_handles.h"
#include "env/dynamics/load.h"
#include "env/dynamics/regressor.h"
#include "env/sim/arm_model.h"
#include "env/sim/dataset.h"
#include "env/sysid/excite.h"
#include "env/sysid/play.h"
#include "tools/common/command.h"
#include "tools/common/env_flags.h"
#include "tools/common/flags.h"

namespace {

using armenv::cli::kExitInvalidInput;
using armenv::cli::kExitOk;
namespace sim = armenv::sim;
namespace sysid = armenv::sysid;
namespace dyn = armenv::dynamics;

std::string Percent(double fraction) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.0f%%", 100 * fraction);
  return text;
}

int RunExcite(int argc, char** argv, int first) {
  armenv::cli::EnvFlags env;
  std::string spec_path, out;
  double duration = 60;
  long long seed = 0;
  sysid::ExciteOptions o;
  armenv::cli::FlagParser flags(
      "armenv sysid excite",
      "armenv sysid excite --model MJCF [--controllers YAML] [--config ENV.yaml] --spec "
      "SPEC|URDF -o FILE.h5 [--duration S] [--period S] [--harmonics L] [--candidates N] "
      "[--refine N] [--seed S]");
  armenv::cli::AddEnvFlags(&flags, &env);
  flags.AddString("spec", &spec_path,
                  "the arm's spec (.yaml) or URDF: its dynamics, limits and base parameters "
                  "(required; the same arm as --model)");
  flags.AddString("out", &out, "(-o) the action file to write, an armenv rollout dataset");
  flags.AddDouble("duration", &duration, "seconds of motion, default 60 (whole periods)");
  flags.AddDouble("period", &o.period, "period T of the Fourier series, s, default 10");
  flags.AddInt("harmonics", &o.harmonics, "harmonics L per joint, default 5");
  flags.AddInt("candidates", &o.candidates, "random trajectories drawn, default 200");
  flags.AddInt("refine", &o.refine_iterations, "coordinate-descent steps, default 300");
  flags.AddDouble("effort-fraction", &o.effort_fraction,
                  "fraction of each effort limit the model's torque may use, default 0.7");
  flags.AddDouble("velocity-fraction", &o.velocity_fraction,
                  "fraction of each velocity limit, default 0.8");
  flags.AddDouble("margin", &o.position_margin,
                  "fraction of each joint range kept free at both ends, default 0.05");
  flags.AddInt64("seed", &seed, "seed of the random search, default 0");
  int rc = kExitOk;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  if (env.model.empty()) return flags.UsageError("--model is required");
  if (spec_path.empty()) return flags.UsageError("--spec is required");
  if (out.empty()) return flags.UsageError("-o FILE is required");
  if (!(duration > 0) || !(o.period > 0) || duration < o.period) {
    return flags.UsageError("--duration and --period must be > 0 and --duration >= --period");
  }
  if (seed < 0) return flags.UsageError("--seed must not be negative");
  o.seed = static_cast<uint64_t>(seed);
  if (std::string e = armenv::CheckReplaceableOutput(out); !e.empty()) {
    return flags.UsageError("-o " + out + " " + e + " (the file is written beside it and renamed)");
  }
  try {
    // the env that plays the trajectory: no task, one episode of the whole duration
    sim::EnvConfig config;
    if (std::string e = armenv::cli::ResolveEnvConfig(env, &config); !e.empty()) {
      return flags.UsageError(e);
    }
    config.task = sim::TaskConfig();
    config.task.kind = sim::TaskKind::kNone;
    const int steps = static_cast<int>(std::llround(duration / config.control_period));
    config.max_episode_steps = steps;
    auto arm = sim::ArmModel::Load(env.model, env.controllers, config);
    if (!arm->has_gains()) {
      std::fprintf(stderr,
                   "armenv sysid excite: %s has no PID gains (give --controllers): the targets "
                   "are position actions\n",
                   env.model.c_str());
      return kExitInvalidInput;
    }
    // the dynamics model: the same joints in the same order
    const dyn::Model model = dyn::LoadModel(spec_path);
    if (model.nv() != arm->nu()) {
      std::fprintf(stderr, "armenv sysid excite: --spec %s has %d joints, --model %s drives %d\n",
                   spec_path.c_str(), model.nv(), env.model.c_str(), arm->nu());
      return kExitInvalidInput;
    }
    for (int k = 0; k < model.nv(); ++k) {
      if (model.bodies[k].joint_name != arm->joints()[k].name) {
        std::fprintf(stderr,
                     "armenv sysid excite: joint %d is %s in --spec %s but %s in --model %s\n",
                     k + 1, model.bodies[k].joint_name.c_str(), spec_path.c_str(),
                     arm->joints()[k].name.c_str(), env.model.c_str());
        return kExitInvalidInput;
      }
    }
    // start where the env resets, and refuse poses in contact (MuJoCo's own collision model)
    const mjModel* m = arm->mj();
    armenv::DataPtr d = armenv::MakeData(m);
    Eigen::VectorXd q_start(model.nv());
    for (int k = 0; k < model.nv(); ++k) q_start[k] = m->qpos0[arm->joints()[k].qpos_adr];
    const sysid::ContactCheck in_contact = [&](const Eigen::VectorXd& q) {
      mju_copy(d->qpos, m->qpos0, m->nq);
      for (int k = 0; k < model.nv(); ++k) d->qpos[arm->joints()[k].qpos_adr] = q[k];
      mj_fwdPosition(m, d.get());
      return d->ncon > 0;
    };
    if (in_contact(q_start)) {
      std::fprintf(stderr, "armenv sysid excite: the reset pose of %s is in contact\n",
                   env.model.c_str());
      return kExitInvalidInput;
    }
    const dyn::BaseParameters base = dyn::ComputeBaseParameters(model);
    const sysid::ExciteResult r = sysid::DesignExcitation(model, base, q_start, o, in_contact);

    // play it in the env, shrink what the PID overshoots, and write the dataset (the file)
    sysid::PlayedPeaks played;
    const sysid::FourierTrajectory final_trajectory =
        sysid::FitToPlayedLimits(arm, model, r.trajectory, o.seed, &played);
    (void)sysid::PlayTrajectory(arm, model, final_trajectory, o.seed, out);
    const double condition =
        sysid::TrajectoryCondition(model, base, final_trajectory, o.samples_per_period);
    std::printf("wrote %s: %d steps of %s s (%s s), %d harmonics of period %s s, %d joints\n",
                out.c_str(), steps, armenv::FormatDouble(config.control_period).c_str(),
                armenv::FormatDouble(steps * config.control_period).c_str(), o.harmonics,
                armenv::FormatDouble(o.period).c_str(), model.nv());
    std::printf(
        "condition number of the base regressor (%d base parameters, columns normalised): "
        "%.4g designed, %.4g the first random draw (%d draws evaluated, %d feasible)\n",
        base.rank, condition, r.random_condition, r.evaluated, r.feasible);
    std::printf("%-24s %10s %10s %10s %12s %12s %12s\n", "joint", "pos peak", "vel peak",
                "eff model", "pos played", "vel played", "eff played");
    for (int k = 0; k < model.nv(); ++k) {
      std::printf("%-24s %10s %10s %10s %12s %12s %12s\n", model.bodies[k].joint_name.c_str(),
                  Percent(r.position_peak[k]).c_str(), Percent(r.velocity_peak[k]).c_str(),
                  Percent(r.effort_peak[k]).c_str(), Percent(played.position[k]).c_str(),
                  Percent(played.velocity[k]).c_str(), Percent(played.effort[k]).c_str());
    }
    std::printf(
        "play it: armenv rollout --model %s%s%s --policy actions:%s --max-episode-steps %d "
        "--task none --out DATA.h5 (with the same --config)\n",
        env.model.c_str(), env.controllers.empty() ? "" : " --controllers ",
        env.controllers.c_str(), out.c_str(), steps);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armenv sysid excite: %s\n", e.what());
    return kExitInvalidInput;
  }
  return kExitOk;
}

}  // namespace

ARMENV_COMMAND("sysid excite",
               "an excitation trajectory for system identification, as an action file", RunExcite);
