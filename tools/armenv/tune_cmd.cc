// armenv tune: per-joint PID tuning of an MJCF arm (Ziegler-Nichols step or ultimate-gain
// method, or the paper's empirical procedure as a refinement), written as ros_control YAML.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "base/io/input_file.h"
#include "base/io/text_io.h"
#include "env/sim/randomize.h"
#include "env/tune/arm_plant.h"
#include "env/tune/samples.h"
#include "env/tune/tuner.h"
#include "mjcf/controllers/ros_controllers.h"
#include "tools/common/command.h"
#include "tools/common/flags.h"

namespace {

using armenv::cli::kExitInvalidInput;
using armenv::cli::kExitOk;
namespace tune = armenv::tune;

// s: the actuator lag zn-ultimate assumes when none is given (a servo drive's current and
// velocity loops; docs/tuning.md)
constexpr double kDefaultUltimateLag = 0.02;

std::string ReadFile(const std::string& path) {
  std::string text;
  if (std::string e = armenv::ReadInputFile(path, &text); !e.empty()) {
    throw std::runtime_error(path + ": cannot read the file: " + e);
  }
  return text;
}

int RunTune(int argc, char** argv, int first) {
  std::string model_path, controllers_path, joint = "all", method, type = "PID", out, report;
  std::vector<double> operating_point;
  double amplitude = 0.5, duration = 4, inner_damping = NAN, actuator_lag = NAN, timestep = 0.001;
  tune::RefineTargets targets;
  std::string randomize;
  int samples = 16;
  long long sample_seed = 0;
  armenv::cli::FlagParser flags(
      "armenv tune",
      "armenv tune --model MJCF [--controllers YAML] --joint NAME|all "
      "--method zn-step|zn-ultimate|refine [--type P|PI|PD|PID] [--actuator-lag TAU] "
      "--out controllers.yaml");
  flags.AddString("model", &model_path, "MJCF file (required)");
  flags.AddString("controllers", &controllers_path,
                  "ros_control YAML with the starting gains (default: the MJCF's armenv_pid_*)");
  flags.AddString("joint", &joint, "joint to tune, or all (default all)");
  flags.AddString("method", &method,
                  "zn-step (open-loop reaction curve, Table 3), zn-ultimate (P-only Ku/Tu, "
                  "Table 4) or refine (the paper's empirical procedure from the starting gains)");
  flags.AddString("type", &type,
                  "which gains are used: P, PI or PID (ZN methods; Tables 3 and 4), or also PD "
                  "(refine; P moves Kp only, PI has no Kd, PD no Ki); default PID");
  flags.AddString("out", &out, "output ros_control YAML (required)");
  flags.AddString("report", &report, "also write the Markdown report to this file");
  flags.AddDoubleList("operating-point", &operating_point,
                      "joint positions (nq) of the operating point (default: qpos0)");
  flags.AddDouble("amplitude", &amplitude,
                  "closed-loop reference step for metrics and refine, rad (default 0.5)");
  flags.AddDouble("duration", &duration, "closed-loop record length, s (default 4)");
  flags.AddDouble("inner-damping", &inner_damping,
                  "velocity damping kept in the loop by the ZN methods, N·m·s/rad (default: "
                  "the joint's starting d gain)");
  flags.AddDouble("actuator-lag", &actuator_lag,
                  "time constant of a first-order lag between the tested joint's controller and "
                  "its torque, s (default: 0.02 for zn-ultimate, which needs one; else 0)");
  flags.AddDouble("timestep", &timestep, "physics timestep, s (default 0.001)");
  flags.AddDouble("rise-time", &targets.rise_time, "refine target: rise time, s (default 0.5)");
  flags.AddDouble("overshoot", &targets.overshoot,
                  "refine target: overshoot, fraction (default 0.05)");
  flags.AddDouble("settling-time", &targets.settling_time,
                  "refine target: 5 % settling time, s (default 1.5)");
  flags.AddDouble("static-error", &targets.static_error,
                  "refine target: static error, fraction of the step (default 0.01)");
  flags.AddString("randomize", &randomize,
                  "randomisation file (the env config's randomize section): judge the start "
                  "and tuned gains over --samples drawn arms; refine targets the worst of them");
  flags.AddInt("samples", &samples, "drawn arms with --randomize, 1..1000 (default 16)");
  flags.AddInt64("seed", &sample_seed,
                 "base seed of the drawn arms: arm i is the env reset with seed + i (default 0)");
  int rc = kExitOk;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  if (flags.Given("samples") && randomize.empty()) {
    return flags.UsageError("--samples needs --randomize");
  }
  if (samples < 1 || samples > tune::kMaxSamples) {
    return flags.UsageError("--samples must be 1.." + std::to_string(tune::kMaxSamples) + ", got " +
                            std::to_string(samples));
  }
  if (model_path.empty()) return flags.UsageError("--model is required");
  if (out.empty()) return flags.UsageError("--out is required");
  if (method.empty()) return flags.UsageError("--method is required");
  tune::TuneOptions options;
  try {
    options.method = tune::ParseTuneMethod(method);
    options.type = tune::ParseControllerType(type);
  } catch (const std::invalid_argument& e) {
    return flags.UsageError(e.what());
  }
  if (options.type == tune::ControllerType::kPD && options.method != tune::TuneMethod::kRefine) {
    return flags.UsageError(
        "--type PD: Ziegler-Nichols' Tables 3 and 4 have no PD rule; use P, "
        "PI or PID, or --method refine");
  }
  if (!(amplitude != 0) || !std::isfinite(amplitude) || !(duration > 0) || !(timestep > 0) ||
      !(targets.rise_time > 0) || !(targets.overshoot > 0) || !(targets.settling_time > 0) ||
      !(targets.static_error > 0)) {
    return flags.UsageError("--amplitude must be non-zero; durations, timestep and targets > 0");
  }
  if (flags.Given("inner-damping") && !(inner_damping >= 0)) {
    return flags.UsageError("--inner-damping must be >= 0");
  }
  if (flags.Given("actuator-lag") && !(actuator_lag >= 0 && std::isfinite(actuator_lag))) {
    return flags.UsageError("--actuator-lag must be a finite time constant >= 0 s");
  }
  if (std::isnan(actuator_lag)) {
    actuator_lag = options.method == tune::TuneMethod::kZnUltimate ? kDefaultUltimateLag : 0;
  }
  options.actuator_lag = actuator_lag;
  options.amplitude = amplitude;
  options.duration = duration;
  options.targets = targets;

  // the model, its starting controllers and the joints to tune
  const std::string xml = ReadFile(model_path);
  const armenv::ControllersConfig start = tune::StartingControllers(model_path, controllers_path);
  for (const auto& w : start.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  armenv::sim::EnvConfig config;
  config.timestep = timestep;
  armenv::sim::EnvConfig drawn_config = config;
  if (!randomize.empty()) {
    try {
      drawn_config.randomize = armenv::sim::LoadRandomizeFile(randomize);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "armenv tune: %s\n", e.what());
      return kExitInvalidInput;
    }
    if (drawn_config.randomize.empty()) {
      std::fprintf(stderr, "armenv tune: %s: randomises nothing\n", randomize.c_str());
      return kExitInvalidInput;
    }
  }
  std::vector<tune::SampleSummary> start_samples, tuned_samples;
  std::vector<std::string> sampled_joints;
  std::vector<std::string> joints;
  for (const auto& c : start.position_controllers) {
    if (joint == "all" || c.joint == joint) joints.push_back(c.joint);
  }
  if (joints.empty()) {
    std::fprintf(stderr, "armenv tune: joint '%s' has no position controller in %s\n",
                 joint.c_str(),
                 controllers_path.empty() ? model_path.c_str() : controllers_path.c_str());
    return kExitInvalidInput;
  }

  // tune each joint against the starting gains of the others
  armenv::ControllersConfig result = start;
  result.warnings.clear();
  std::vector<tune::JointTuning> tunings;
  int failed = 0;
  for (const std::string& name : joints) {
    const armenv::JointPositionControllerConfig* c = start.FindJoint(name);
    const tune::LoopGains start_gains = tune::ToLoopGains(c->pid);
    tune::TuneOptions o = options;
    o.inner_damping = std::isnan(inner_damping) ? start_gains.d : inner_damping;
    tune::ArmPlantOptions po;
    po.operating_point = operating_point;
    po.inner_damping = o.inner_damping;
    po.actuator_lag = actuator_lag;
    tune::ArmPlant plant(xml, model_path, start, config, name, po);
    o.ultimate.kp_start = std::max(1e-6, start_gains.p);
    o.ultimate.kp_max = std::max(1.0, start_gains.p) * 1e5;
    o.ultimate.duration = 4;
    o.ultimate.max_duration = 16;
    // with --randomize: the drawn arms (refine runs on their worst case)
    std::unique_ptr<tune::SampledArmPlant> sampled;
    if (!randomize.empty()) {
      sampled = std::make_unique<tune::SampledArmPlant>(
          xml, model_path, start, drawn_config, name, po, samples,
          static_cast<uint64_t>(sample_seed), targets);
    }
    tune::LoopPlant& tuned_on = sampled && options.method == tune::TuneMethod::kRefine
                                    ? static_cast<tune::LoopPlant&>(*sampled)
                                    : static_cast<tune::LoopPlant&>(plant);
    try {
      tune::JointTuning t = tune::TuneJoint(tuned_on, start_gains, o);
      t.joint = name;
      if (sampled) {
        sampled_joints.push_back(name);
        start_samples.push_back(sampled->Evaluate(start_gains, amplitude, duration));
        tuned_samples.push_back(sampled->Evaluate(t.tuned, amplitude, duration));
      }
      for (auto& c : result.position_controllers) {
        if (c.joint == name) c.pid = tune::ToPidGains(t.tuned);
      }
      tunings.push_back(t);
      std::fprintf(stderr, "armenv tune: %s: p %s i %s d %s i_clamp %s\n", name.c_str(),
                   armenv::FormatDouble(t.tuned.p).c_str(), armenv::FormatDouble(t.tuned.i).c_str(),
                   armenv::FormatDouble(t.tuned.d).c_str(),
                   armenv::FormatDouble(t.tuned.i_clamp).c_str());
    } catch (const tune::TuneError& e) {
      ++failed;
      std::fprintf(stderr, "armenv tune: %s\n", e.what());
    }
  }

  // the YAML (every controller with an explicit i_clamp) and the report
  std::string header = "generated by armenv tune --method " + method + " --type " + type +
                       " from " + (controllers_path.empty() ? model_path : controllers_path);
  if (actuator_lag > 0) {
    header += "\nfor an actuator lag of " + armenv::FormatDouble(actuator_lag) + " s";
  }
  if (failed)
    header += "\n" + std::to_string(failed) +
              " joint(s) could not be tuned and keep "
              "their starting gains";
  std::ofstream yaml(out, std::ios::binary);
  yaml << armenv::WriteControllersYaml(result, header);
  if (!yaml) {
    std::fprintf(stderr, "armenv tune: %s: cannot write the file\n", out.c_str());
    return kExitInvalidInput;
  }
  std::string md =
      tune::TuningReportMarkdown(tunings, controllers_path.empty() ? "start" : "given");
  if (!randomize.empty()) {
    md += "\nOver " + std::to_string(samples) + " arms drawn by " + randomize + " (seed " +
          std::to_string(sample_seed) + "; " +
          (options.method == tune::TuneMethod::kRefine ? "refined on the worst of them"
                                                       : "tuned on the nominal arm") +
          "):\n\n";
    md += tune::SampleReportMarkdown(sampled_joints, start_samples, tuned_samples,
                                     controllers_path.empty() ? "start" : "given", method);
  }
  std::fputs(md.c_str(), stdout);
  if (!report.empty()) {
    std::ofstream r(report, std::ios::binary);
    r << md;
    if (!r) {
      std::fprintf(stderr, "armenv tune: %s: cannot write the file\n", report.c_str());
      return kExitInvalidInput;
    }
  }
  return failed ? kExitInvalidInput : kExitOk;
}

}  // namespace

ARMENV_COMMAND("tune", "PID tuning per joint (Ziegler-Nichols or refinement) to ros_control YAML",
               RunTune);
