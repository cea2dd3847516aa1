// armenv sysid excite: an excitation trajectory for identification, written as an action file
// (an armenv rollout dataset of the trajectory's position targets) that
// `armenv rollout --policy actions:FILE` plays.
// armenv sysid fit: the base parameters, joint friction, damping and armature fitted to a
// recorded rollout, written as an updated spec, with a report (and the held-out replay).
// Flag parsing and printing only; the work is in env/sysid (docs/sysid.md).
#include <mujoco/mujoco.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "base/io/input_file.h"
#include "base/io/output_file.h"
#include "base/io/text_io.h"
#include "env/dynamics/load.h"
#include "env/dynamics/regressor.h"
#include "env/dynamics/urdf_model.h"
#include "env/net/joint_state_log.h"
#include "env/sim/arm_model.h"
#include "env/sim/dataset.h"
#include "env/sysid/excite.h"
#include "env/sysid/fit.h"
#include "env/sysid/lag.h"
#include "env/sysid/play.h"
#include "env/sysid/replay.h"
#include "env/sysid/spec_out.h"
#include "mjcf/model/spec.h"
#include "mjcf/model/urdf_writer.h"
#include "tools/common/command.h"
#include "tools/common/env_flags.h"
#include "tools/common/flags.h"

namespace {

using armenv::cli::kExitInvalidInput;
using armenv::cli::kExitOk;
namespace sim = armenv::sim;
namespace net = armenv::net;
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
    config.task.name = "none";
    const int steps = static_cast<int>(std::llround(duration / config.control_period));
    config.max_episode_steps = steps;
    auto arm = sim::ArmModel::Load(env.model, env.controllers, config);
    if (config.control_period > config.timestep * (1 + 1e-9)) {
      std::fprintf(stderr,
                   "warning: control_period %s s over timestep %s s: the recording's efforts "
                   "will be only the last substep's (for sysid fit, give a --config with "
                   "control_period = timestep)\n",
                   armenv::FormatDouble(config.control_period).c_str(),
                   armenv::FormatDouble(config.timestep).c_str());
    }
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
    Eigen::VectorXd q_start(model.nv());
    for (int k = 0; k < model.nv(); ++k) q_start[k] = m->qpos0[arm->joints()[k].qpos_adr];
    const sysid::ContactCheck in_contact = sysid::ArmContactCheck(arm);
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
        "%.4g designed, %.4g the first random draw (%d draws evaluated, %d feasible); %.4g as "
        "written (amplitudes shrunk to the played limits)\n",
        base.rank, r.condition, r.random_condition, r.evaluated, r.feasible, condition);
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

// (path, text) => written through a temporary renamed over it; throws naming the path
void WriteOutput(const std::string& path, const std::string& text) {
  armenv::AtomicOutputFile file(path);
  {
    std::ofstream out(file.temp(), std::ios::binary);
    out << text;
    out.flush();
    if (!out) throw std::runtime_error("cannot write " + path);
  }
  file.Commit();
}

std::string G(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.6g", v);
  return text;
}

nlohmann::json VectorJson(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (int i = 0; i < v.size(); ++i) j.push_back(v[i]);
  return j;
}

std::string Row(const Eigen::VectorXd& v) {
  std::string out;
  for (int i = 0; i < v.size(); ++i) out += " " + G(v[i]);
  return out;
}

int RunFit(int argc, char** argv, int first) {
  std::string data_path, spec_path, out, heldout, controllers, report_path, noise, server,
      config_out, heldout_csv;
  int episode = 0, heldout_episode = 0, env_id = 0;
  sysid::LagOptions lag_options;
  bool actuator_only = false;
  long long noise_seed = 0;
  double cutoff = 20, seconds = 0;
  sysid::FitOptions fo;
  armenv::cli::FlagParser flags(
      "armenv sysid fit",
      "armenv sysid fit --data ROLLOUT.h5|LCM_LOG --spec SPEC.yaml -o FITTED.yaml [--episode N] "
      "[--server NAME] [--env N] "
      "[--cutoff HZ] [--min-speed V] [--heldout ROLLOUT.h5 [--heldout-episode N] "
      "[--controllers YAML]] [--report REPORT.json] [--seconds S] [--noise QPOS,QVEL,EFFORT "
      "[--noise-seed N]] [--config-out ENV.yaml [--max-delay N] [--actuator-only]] "
      "[--heldout-csv FILE.csv]");
  flags.AddString("data", &data_path,
                  "an armenv-format rollout (armenv rollout / sysid excite) recorded with "
                  "control_period = timestep, or an LCM log (lcm-logger) of a joint-state stream "
                  "(ARMENV/<server>/JOINT_STATE, joint_state_t) sampled every physics step "
                  "(required)");
  flags.AddInt("episode", &episode,
               "episode of --data to fit, default 0 (in an LCM log: the env's episodes, split "
               "where its sim_time restarts)");
  flags.AddString("server", &server,
                  "LCM log: the server_name whose joint states to read (default: the log's "
                  "only one)");
  flags.AddInt("env", &env_id, "LCM log: the env id whose joint states to read, default 0");
  flags.AddString("spec", &spec_path, "the arm's spec, the prior (required)");
  flags.AddString("out", &out, "(-o) the fitted spec to write (required)");
  flags.AddDouble("cutoff", &cutoff,
                  "zero-phase low-pass cutoff, Hz (2nd-order Butterworth run forward and "
                  "backward), default 20; 0 = no filter");
  flags.AddDouble("min-speed", &fo.min_speed,
                  "drop a joint's rows where it moves slower than this, rad/s, default 0.05");
  flags.AddString("heldout", &heldout,
                  "a rollout not fitted: its actions replayed on the prior and the fitted spec");
  flags.AddInt("heldout-episode", &heldout_episode, "episode of --heldout, default 0");
  flags.AddString("controllers", &controllers,
                  "ros_control gains for the replay (default: the held-out file's `controllers`)");
  flags.AddString("report", &report_path, "also write the report as JSON to this file");
  flags.AddString("heldout-csv", &heldout_csv,
                  "with --heldout: write its qpos per step as CSV (time, then per joint the "
                  "recorded, the prior's and the fitted spec's replay) for "
                  "scripts/plot_sysid.py");
  flags.AddString("config-out", &config_out,
                  "write the env config with the fitted actuator lag and action delay "
                  "(actuators: lag, action_delay) to this file: the recording's config, or the "
                  "defaults at its step; needs torque commands in the data");
  flags.AddBool("actuator-only", &actuator_only,
                "fit only the actuator's lag and delay (a drive on a test bench, or data the "
                "inertial fit cannot use): needs --config-out, writes no spec");
  flags.AddInt("max-delay", &lag_options.max_delay,
               "actuator fit: action delays searched, control steps, default 10");
  flags.AddString("noise", &noise,
                  "add white sensor noise to the data before the fit, for identifiability "
                  "studies on simulated data: qpos rad, qvel rad/s and effort as a fraction of "
                  "each joint's limit, e.g. 1.4e-5,1e-3,1e-3 (docs/sysid.md)");
  flags.AddInt64("noise-seed", &noise_seed, "seed of --noise, default 0");
  flags.AddDouble("seconds", &seconds,
                  "fit only the first S seconds of the (filtered) data, to measure how much data "
                  "each parameter needs; default all");
  int rc = kExitOk;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  if (data_path.empty()) return flags.UsageError("--data is required");
  if (spec_path.empty()) return flags.UsageError("--spec is required");
  if (actuator_only) {
    if (config_out.empty()) return flags.UsageError("--actuator-only needs --config-out");
    if (!out.empty() || !heldout.empty()) {
      return flags.UsageError("--actuator-only writes no spec: give neither -o nor --heldout");
    }
  } else if (out.empty()) {
    return flags.UsageError("-o FITTED.yaml is required");
  }
  if (episode < 0 || heldout_episode < 0) return flags.UsageError("episodes are >= 0");
  if (env_id < 0) return flags.UsageError("--env must be >= 0");
  if (lag_options.max_delay < 0 || lag_options.max_delay > sim::kMaxActionDelay) {
    return flags.UsageError("--max-delay must be in 0.." + std::to_string(sim::kMaxActionDelay));
  }
  if (!(fo.min_speed >= 0)) return flags.UsageError("--min-speed must be >= 0");
  if (!(seconds >= 0) || !std::isfinite(seconds)) {
    return flags.UsageError("--seconds must be > 0 (or 0 for all the data)");
  }
  double noise_level[3] = {0, 0, 0};
  if (!noise.empty()) {
    std::stringstream in(noise);
    std::string part;
    int n = 0;
    while (std::getline(in, part, ',')) {
      if (n >= 3 || !armenv::ParseDouble(part, &noise_level[n]) || !(noise_level[n] >= 0) ||
          !std::isfinite(noise_level[n])) {
        return flags.UsageError("--noise wants three finite levels >= 0, QPOS,QVEL,EFFORT; got '" +
                                noise + "'");
      }
      ++n;
    }
    if (n != 3) {
      return flags.UsageError("--noise wants three levels QPOS,QVEL,EFFORT; got '" + noise + "'");
    }
  }
  if (!heldout_csv.empty() && heldout.empty()) {
    return flags.UsageError("--heldout-csv needs --heldout");
  }
  for (const std::string& o : {out, report_path, config_out, heldout_csv}) {
    if (o.empty()) continue;
    if (std::string e = armenv::CheckReplaceableOutput(o); !e.empty()) {
      return flags.UsageError(o + " " + e + " (it is written beside and renamed over)");
    }
  }
  try {
    // the prior: the spec and its dynamics model
    std::string spec_text;
    if (std::string e = armenv::ReadInputFile(spec_path, &spec_text); !e.empty()) {
      throw std::invalid_argument(spec_path + " " + e);
    }
    const armenv::model::RobotSpec spec = armenv::model::ParseSpec(spec_text, spec_path);
    const dyn::Model model = dyn::ModelFromUrdfString(armenv::model::SpecToUrdf(spec), spec_path);
    const int nv = model.nv();
    Eigen::VectorXd armature(nv);
    for (int k = 0; k < nv; ++k) armature[k] = spec.joints[k].armature;

    // the data, the fit
    sim::RecordedEpisode rec;
    if (net::IsLcmLog(data_path)) {
      net::JointStateLogOptions lo;
      lo.server = server;
      lo.env_id = env_id;
      lo.episode = episode;
      for (const auto& b : model.bodies) lo.joints.push_back(b.joint_name);
      net::JointStateLogSummary ls;
      rec = net::ReadJointStateLog(data_path, lo, &ls);
      std::printf(
          "LCM log %s: %d events, %d joint states of server %s, env %d episode %d of %d: %d "
          "samples (%d exact repeats dropped)\n",
          data_path.c_str(), ls.events, ls.joint_states, ls.server.c_str(), env_id, episode,
          ls.episodes, ls.samples, ls.repeats);
      if (ls.command_note.empty()) {
        std::printf("commands: %d steps' %s actions from the log's step requests and replies\n",
                    ls.commands, rec.action_mode.c_str());
      } else {
        std::printf("commands: none used (%d step requests in the log): %s\n", ls.step_requests,
                    ls.command_note.c_str());
      }
    } else {
      if (!server.empty() || env_id != 0) {
        throw std::invalid_argument(data_path +
                                    ": --server and --env choose a stream in an LCM log; this is "
                                    "not one");
      }
      rec = sim::ReadRecordedEpisode(data_path, episode);
    }
    if (std::string w = sysid::CheckJointNames(rec, model, data_path); !w.empty()) {
      std::fprintf(stderr, "%s\n", w.c_str());
    }
    if (!noise.empty()) {
      Eigen::VectorXd limit(nv);
      for (int k = 0; k < nv; ++k) limit[k] = model.bodies[k].effort;
      sysid::AddSensorNoise(&rec, nv, noise_level[0], noise_level[1], noise_level[2], limit,
                            static_cast<uint64_t>(noise_seed));
    }
    // one physics step per recorded step, or the efforts are only the last substep's
    if (!rec.config_yaml.empty()) {
      const sim::EnvConfig c = sim::ParseEnvConfigYaml(rec.config_yaml, data_path);
      if (c.control_period > c.timestep * (1 + 1e-9)) {
        std::fprintf(stderr,
                     "warning: %s was recorded with control_period %s s over timestep %s s: each "
                     "effort is only the last substep's, so the fit is approximate (record with "
                     "control_period = timestep)\n",
                     data_path.c_str(), G(c.control_period).c_str(), G(c.timestep).c_str());
      }
    }
    const sysid::Samples raw = sysid::SamplesFromEpisode(rec, nv, data_path);
    sysid::Samples samples = sysid::FilterSamples(raw, cutoff);
    if (seconds > 0) samples = sysid::FirstSeconds(samples, seconds);
    sysid::FitResult fit;
    if (!actuator_only) fit = sysid::FitParameters(model, armature, samples, fo);

    // the actuator: lag and delay from the torque commands and the applied efforts
    Eigen::VectorXd effort_low(nv), effort_high(nv);
    for (int k = 0; k < nv; ++k) {
      const double e = model.bodies[k].effort > 0 ? model.bodies[k].effort : HUGE_VAL;
      effort_low[k] = -e;
      effort_high[k] = e;
    }
    Eigen::MatrixXd commands, efforts;
    const std::string lag_note =
        sysid::LagDataFromEpisode(rec, nv, effort_low, effort_high, &commands, &efforts);
    sysid::LagFit lag;
    sim::EnvConfig fitted_config;
    if (!rec.config_yaml.empty()) {
      fitted_config = sim::ParseEnvConfigYaml(rec.config_yaml, data_path);
    } else {
      fitted_config.timestep = raw.dt;
      fitted_config.control_period = raw.dt;
    }
    if (lag_note.empty()) {
      lag = sysid::FitActuatorLag(commands, efforts, fitted_config.control_period, effort_low,
                                  effort_high, lag_options);
      fitted_config.actuators.lag = sim::JointValues();
      fitted_config.actuators.lag.given = true;
      for (int k = 0; k < nv; ++k) {
        fitted_config.actuators.lag.joints.emplace_back(model.bodies[k].joint_name,
                                                        lag.joints[k].tau);
      }
      fitted_config.actuators.action_delay = lag.delay;
    } else if (!config_out.empty()) {
      throw std::invalid_argument("--config-out " + config_out +
                                  ": the actuator lag cannot be fitted: " + lag_note);
    }
    const std::string fitted_config_text =
        config_out.empty() ? "" : sim::WriteEnvConfigYaml(fitted_config);
    if (!config_out.empty()) (void)sim::ParseEnvConfigYaml(fitted_config_text, config_out);
    const std::string fitted_text =
        actuator_only ? ""
                      : sysid::FittedSpecYaml(
                            spec_text, spec, model, fit.pi_fit,
                            "fitted by armenv sysid fit to " + data_path + " (episode " +
                                std::to_string(episode) + ") from " + spec_path +
                                "\nmoving links: explicit inertials (their shapes are "
                                "geometry only); joints: fitted damping, friction, armature");

    // the held-out replay: the prior's spec and the fitted one, through URDF and MJCF
    Eigen::VectorXd before, after;
    double heldout_seconds = 0;
    std::string heldout_csv_text;
    if (!heldout.empty()) {
      const sim::RecordedEpisode held = sim::ReadRecordedEpisode(heldout, heldout_episode);
      std::string gains_path = controllers.empty() ? held.controllers_path : controllers;
      std::string gains;
      if (!gains_path.empty()) {
        if (std::string e = armenv::ReadInputFile(gains_path, &gains); !e.empty()) {
          throw std::invalid_argument("controllers " + gains_path + " " + e);
        }
      }
      const armenv::model::RobotSpec fitted = armenv::model::ParseSpec(fitted_text, out);
      const Eigen::MatrixXd recorded = sysid::RecordedQpos(held, nv);
      const Eigen::MatrixXd prior_qpos =
          sysid::ReplayEpisode(sysid::MjcfFromSpec(spec), gains, held, heldout_episode);
      const Eigen::MatrixXd fitted_qpos =
          sysid::ReplayEpisode(sysid::MjcfFromSpec(fitted), gains, held, heldout_episode);
      before = sysid::RmsPerJoint(prior_qpos, recorded);
      after = sysid::RmsPerJoint(fitted_qpos, recorded);
      const double period = sim::ParseEnvConfigYaml(held.config_yaml, heldout).control_period;
      heldout_seconds = (recorded.rows() - 1) * period;
      if (!heldout_csv.empty()) {
        std::string& csv = heldout_csv_text;
        csv = "time";
        for (const char* what : {"recorded", "prior", "fitted"}) {
          for (int k = 0; k < nv; ++k)
            csv += std::string(",") + what + ":" + model.bodies[k].joint_name;
        }
        csv += "\n";
        char cell[32];
        for (Eigen::Index t = 0; t < recorded.rows(); ++t) {
          std::snprintf(cell, sizeof(cell), "%.6f", t * period);
          csv += cell;
          for (const Eigen::MatrixXd* m : {&recorded, &prior_qpos, &fitted_qpos}) {
            for (int k = 0; k < nv; ++k) {
              std::snprintf(cell, sizeof(cell), ",%.10g", (*m)(t, k));
              csv += cell;
            }
          }
          csv += "\n";
        }
      }
    }

    // the report
    const std::vector<std::string> names = dyn::StandardParameterNames(model);
    const dyn::BaseParameters& base = fit.base;
    nlohmann::json j;
    j["data"] = {{"file", data_path},         {"episode", episode},     {"samples", samples.rows()},
                 {"dt", samples.dt},          {"cutoff_hz", cutoff},    {"equations", fit.rows},
                 {"min_speed", fo.min_speed}, {"seconds", fit.duration}};
    if (!noise.empty()) {
      j["data"]["noise"] = {{"qpos", noise_level[0]},
                            {"qvel", noise_level[1]},
                            {"effort_fraction", noise_level[2]},
                            {"seed", noise_seed}};
      std::printf("noise added: qpos %s rad, qvel %s rad/s, effort %s of each limit (seed %lld)\n",
                  G(noise_level[0]).c_str(), G(noise_level[1]).c_str(), G(noise_level[2]).c_str(),
                  noise_seed);
    }
    std::printf("data: %s episode %d: %d samples at %s s (%s s) after the filter (%s), %s\n",
                data_path.c_str(), episode, samples.rows(), G(samples.dt).c_str(),
                G(samples.rows() * samples.dt).c_str(),
                cutoff > 0 ? ("zero-phase Butterworth at " + G(cutoff) + " Hz, " +
                              G(sysid::kEdgeTrim) + " s trimmed at each end")
                                 .c_str()
                           : "none",
                actuator_only ? "the actuator only"
                              : (std::to_string(fit.rows) +
                                 " equations (rows with |qd| >= " + G(fo.min_speed) + ")")
                                    .c_str());
    if (lag_note.empty()) {
      std::printf(
          "actuator (%d steps of torque commands, %.3f s): action delay %d control steps "
          "(%s s); first-order lag per joint:\n",
          lag.steps, lag.seconds, lag.delay, G(lag.delay * fitted_config.control_period).c_str());
      nlohmann::json jj = nlohmann::json::array();
      for (int k = 0; k < nv; ++k) {
        const sysid::JointLag& l = lag.joints[k];
        std::printf(
            "  %-24s tau %10s s +- %-10s %-15s own delay %d; effort residual %s N m "
            "(without a lag %s)\n",
            model.bodies[k].joint_name.c_str(), G(l.tau).c_str(), G(l.tau_se).c_str(),
            l.identified ? "well identified" : (l.tau == 0 ? "no lag measured" : "not identified"),
            l.best_delay, G(l.residual_rms).c_str(), G(l.no_lag_rms).c_str());
        jj.push_back({{"joint", model.bodies[k].joint_name},
                      {"tau", l.tau},
                      {"standard_error", std::isfinite(l.tau_se) ? nlohmann::json(l.tau_se)
                                                                 : nlohmann::json(nullptr)},
                      {"well_identified", l.identified},
                      {"own_delay", l.best_delay},
                      {"residual_rms", l.residual_rms},
                      {"no_lag_rms", l.no_lag_rms}});
      }
      j["actuator"] = {{"fitted", true},
                       {"action_delay", lag.delay},
                       {"control_period", fitted_config.control_period},
                       {"cost_by_delay", lag.cost},
                       {"joints", jj}};
    } else {
      std::printf("actuator lag: not fitted: %s\n", lag_note.c_str());
      j["actuator"] = {{"fitted", false}, {"note", lag_note}};
    }
    if (!actuator_only) {
      std::printf(
          "fit: %d base parameters of %d standard ones in %.3f s; physical consistency: %s\n",
          base.rank, static_cast<int>(names.size()), fit.seconds,
          fit.refit ? "the least-squares estimate was not consistent: refit in "
                      "log-Cholesky coordinates"
                    : "the least-squares estimate is consistent (prior moved the least)");
      for (const auto& c : fit.clamped) std::printf("  clamped to 0: %s\n", c.c_str());
      std::printf("torque residual RMS per joint, N m: prior%s; least squares%s; consistent%s\n",
                  Row(fit.residual_rms_prior).c_str(), Row(fit.residual_rms).c_str(),
                  Row(fit.residual_rms_fit).c_str());
      std::printf(
          "\nbase parameters (value +- standard error; well identified: relative error "
          "< %s):\n",
          Percent(sysid::kIdentifiedRelativeSe).c_str());
      std::printf("  %3s %12s %10s %9s %5s %12s %12s  %s\n", "#", "estimate", "std.err", "rel",
                  "well", "prior", "consistent", "combination");
      nlohmann::json jb = nlohmann::json::array();
      for (int a = 0; a < base.rank; ++a) {
        const double rel = fit.beta_se[a] / std::max(std::abs(fit.beta_ls[a]), 1e-300);
        std::printf("  %3d %12s %10s %9s %5s %12s %12s  %s\n", a + 1, G(fit.beta_ls[a]).c_str(),
                    G(fit.beta_se[a]).c_str(),
                    (rel < 10 ? G(100 * rel) + "%" : std::string(">999%")).c_str(),
                    fit.well_identified(a) ? "yes" : "no", G(fit.beta_prior[a]).c_str(),
                    G(fit.beta_fit[a]).c_str(), base.names[a].c_str());
        jb.push_back({{"combination", base.names[a]},
                      {"estimate", fit.beta_ls[a]},
                      {"standard_error", fit.beta_se[a]},
                      {"well_identified", fit.well_identified(a)},
                      {"contribution", fit.contribution[a]},
                      {"prior", fit.beta_prior[a]},
                      {"consistent", fit.beta_fit[a]}});
      }
      j["base_parameters"] = jb;
      std::printf(
          "\nstandard parameters (base: a base parameter of its own; combined: only in "
          "the combinations above; none: moves no joint, the prior's value kept):\n");
      nlohmann::json js = nlohmann::json::array();
      for (size_t c = 0; c < names.size(); ++c) {
        const bool alone = std::find(base.independent.begin(), base.independent.end(),
                                     static_cast<int>(c)) != base.independent.end() &&
                           base.map.col(static_cast<Eigen::Index>(c)).lpNorm<1>() == 1;
        const char* status = base.unidentifiable[c] ? "none" : alone ? "base" : "combined";
        std::printf("  %-32s %12s -> %12s  %s\n", names[c].c_str(), G(fit.pi_prior[c]).c_str(),
                    G(fit.pi_fit[c]).c_str(), status);
        js.push_back({{"name", names[c]},
                      {"prior", fit.pi_prior[c]},
                      {"fitted", fit.pi_fit[c]},
                      {"identifiable", status}});
      }
      j["standard_parameters"] = js;
      j["fit"] = {{"seconds", fit.seconds},
                  {"refit", fit.refit},
                  {"clamped", fit.clamped},
                  {"residual_rms_prior", VectorJson(fit.residual_rms_prior)},
                  {"residual_rms", VectorJson(fit.residual_rms)},
                  {"residual_rms_consistent", VectorJson(fit.residual_rms_fit)}};
    }
    if (!heldout.empty()) {
      std::printf(
          "\nheld-out %s episode %d (%s s replayed): qpos RMS per joint, rad: before%s; "
          "after%s; %s\n",
          heldout.c_str(), heldout_episode, G(heldout_seconds).c_str(), Row(before).c_str(),
          Row(after).c_str(),
          after.norm() > 0 && before.norm() > 0
              ? (G(before.norm() / after.norm()) + "x smaller overall").c_str()
              : (after.norm() == 0 ? "replayed exactly" : "the prior replayed it exactly"));
      j["heldout"] = {{"file", heldout},
                      {"episode", heldout_episode},
                      {"rms_before", VectorJson(before)},
                      {"rms_after", VectorJson(after)}};
    }
    // outputs last, each complete or not at all
    if (!actuator_only) WriteOutput(out, fitted_text);
    if (!config_out.empty()) WriteOutput(config_out, fitted_config_text);
    if (!heldout_csv.empty()) WriteOutput(heldout_csv, heldout_csv_text);
    if (!report_path.empty()) WriteOutput(report_path, j.dump(2) + "\n");
    std::printf("\nwrote");
    const char* sep = " ";
    for (const std::string* o : {&out, &config_out, &heldout_csv, &report_path}) {
      if (o->empty()) continue;
      std::printf("%s%s", sep, o->c_str());
      sep = " and ";
    }
    std::printf("\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "armenv sysid fit: %s\n", e.what());
    return kExitInvalidInput;
  }
  return kExitOk;
}

}  // namespace

ARMENV_COMMAND("sysid excite",
               "an excitation trajectory for system identification, as an action file", RunExcite);
ARMENV_COMMAND("sysid fit", "fit a spec's inertial and joint parameters to a recorded rollout",
               RunFit);
