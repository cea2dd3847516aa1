#include "env/tune/curves.h"

#include <climits>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "base/io/text_io.h"
#include "env/sim/env.h"

namespace armenv::tune {

std::vector<JointCurve> RecordCurves(const std::string& mjcf_xml, const std::string& mjcf_name,
                                     const std::string& controllers_yaml,
                                     const sim::EnvConfig& config,
                                     const std::vector<sim::TrackStep>& steps, double duration) {
  if (steps.empty()) throw std::invalid_argument("curves: the step sequence is empty");
  if (!(duration > 0) || !std::isfinite(duration)) {
    throw std::invalid_argument("curves: the duration must be > 0");
  }
  // one env step = one physics step, the track task carries the sequence
  sim::EnvConfig c = config;
  c.control_period = c.timestep;
  c.max_episode_steps = INT_MAX;
  c.reset_noise = 0;
  c.task = sim::TaskConfig{};
  c.task.name = "track";
  c.task.params.SetNode("steps", sim::StepSequenceNode(steps));
  auto arm = sim::ArmModel::FromStrings(mjcf_xml, controllers_yaml, c, mjcf_name, "controllers");
  if (!arm->has_gains()) throw std::invalid_argument(mjcf_name + ": the model has no PID gains");
  sim::Env env(arm);
  env.Reset(0);

  const int nu = arm->nu();
  const auto& joints = arm->joints();
  const sim::ObservationField* err_field = arm->observation_spec().Find("pid_error");
  std::vector<JointCurve> curves(nu);
  const int samples = static_cast<int>(std::floor(duration / c.timestep + 1e-9));
  for (int k = 0; k < nu; ++k) {
    curves[k].joint = joints[k].name;
    curves[k].time.reserve(samples);
  }
  std::vector<double> q0(nu), command(nu), obs(env.observation_size());
  const mjData* d = env.data();
  for (int k = 0; k < nu; ++k) q0[k] = d->qpos[joints[k].qpos_adr];
  sim::StepResult result;
  for (int s = 0; s < samples; ++s) {
    // state before the step, the command of the step, then what the PID made of them
    const double t = d->time;
    arm->TrackReference(t, q0.data(), command.data());
    for (int k = 0; k < nu; ++k) {
      curves[k].time.push_back(t);
      curves[k].command.push_back(command[k]);
      curves[k].position.push_back(d->qpos[joints[k].qpos_adr]);
    }
    env.Step(sim::ActionMode::kPosition, command.data(), nu, &result);
    if (result.diverged) {
      throw std::runtime_error(mjcf_name + ": the simulation diverged at t = " + FormatDouble(t) +
                               " s");
    }
    env.Observe(obs.data());
    for (int k = 0; k < nu; ++k) {
      curves[k].error.push_back(obs[err_field->offset + k]);
      curves[k].control.push_back(env.effort()[k]);
    }
  }
  return curves;
}

void WriteCurveCsv(const JointCurve& curve, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  out << "time,command,position,error,control\n";
  for (size_t k = 0; k < curve.time.size(); ++k) {
    out << FormatDouble(curve.time[k]) << ',' << FormatDouble(curve.command[k]) << ','
        << FormatDouble(curve.position[k]) << ',' << FormatDouble(curve.error[k]) << ','
        << FormatDouble(curve.control[k]) << '\n';
  }
  if (!out) throw std::runtime_error(path + ": cannot write the file");
}

}  // namespace armenv::tune
