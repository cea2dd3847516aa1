// armenv curves: per-joint response curves (command, position, error, control at the physics
// rate) of a step sequence in position mode, one CSV per joint, like the paper's Charts 1-5.
#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "base/io/input_file.h"
#include "base/io/text_io.h"
#include "env/sim/rollout.h"
#include "env/tune/arm_plant.h"
#include "env/tune/curves.h"
#include "mjcf/controllers/ros_controllers.h"
#include "tools/common/command.h"
#include "tools/common/flags.h"

namespace {

using armenv::cli::kExitInvalidInput;
using armenv::cli::kExitOk;
namespace sim = armenv::sim;
namespace tune = armenv::tune;

int RunCurves(int argc, char** argv, int first) {
  std::string model_path, controllers_path, config_path, out;
  double duration = 0, timestep = 0.001;
  armenv::cli::FlagParser flags(
      "armenv curves",
      "armenv curves --model MJCF [--controllers YAML] [--config ENV.yaml] --out DIR "
      "[--duration S]");
  flags.AddString("model", &model_path, "MJCF file (required)");
  flags.AddString("controllers", &controllers_path,
                  "ros_control YAML with the PID gains (default: the MJCF's armenv_pid_*)");
  flags.AddString("config", &config_path,
                  "env config YAML: its track steps replace the default sequence");
  flags.AddString("out", &out, "output folder, one JOINT.csv per joint (required)");
  flags.AddDouble("duration", &duration, "s (default: the last step's time + 2.5)");
  flags.AddDouble("timestep", &timestep, "physics timestep, s (default 0.001)");
  int rc = kExitOk;
  if (!flags.Parse(argc, argv, first, &rc)) return rc;
  if (model_path.empty()) return flags.UsageError("--model is required");
  if (out.empty()) return flags.UsageError("--out is required");
  if (flags.Given("duration") && !(duration > 0)) return flags.UsageError("--duration must be > 0");
  if (!(timestep > 0)) return flags.UsageError("--timestep must be > 0");

  // the gains (YAML or MJCF numerics) and the step sequence
  const armenv::ControllersConfig controllers =
      tune::StartingControllers(model_path, controllers_path);
  for (const auto& w : controllers.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  sim::EnvConfig config;
  if (!config_path.empty()) config = sim::LoadEnvConfigFile(config_path);
  config.timestep = timestep;
  std::vector<sim::TrackStep> steps = config.task.name == "track" ? sim::StepSequenceOf(config.task)
                                                                  : std::vector<sim::TrackStep>();
  if (steps.empty()) {
    sim::EnvConfig probe = config;
    probe.task = sim::TaskConfig();
    steps = sim::DefaultStepSequence(*sim::ArmModel::Load(model_path, controllers_path, probe));
  }
  if (!flags.Given("duration")) duration = steps.back().time + 2.5;

  std::string xml;
  if (std::string e = armenv::ReadInputFile(model_path, &xml); !e.empty()) {
    throw std::runtime_error(model_path + ": cannot read the file: " + e);
  }
  const auto curves = tune::RecordCurves(xml, model_path, armenv::WriteControllersYaml(controllers),
                                         config, steps, duration);
  if (mkdir(out.c_str(), 0755) != 0 && errno != EEXIST) {
    std::fprintf(stderr, "armenv curves: %s: %s\n", out.c_str(), std::strerror(errno));
    return kExitInvalidInput;
  }
  for (const auto& c : curves) {
    const std::string path = out + "/" + c.joint + ".csv";
    tune::WriteCurveCsv(c, path);
    std::printf("wrote %s (%zu rows)\n", path.c_str(), c.time.size());
  }
  return kExitOk;
}

}  // namespace

ARMENV_COMMAND("curves", "per-joint response curves of the paper's step sequence to CSV",
               RunCurves);
