// Response curves like the paper's Charts 1–5: for every actuated joint, the command (the PID
// target), the position, the PID error and the control (the applied effort), at the physics
// rate, while the arm runs a step sequence in position mode. Every joint is recorded all the
// time, so the jolts that moving one joint causes on the others (section 4.4) are in the data.
//
// Row k of joint j is (t_k, command_k, position_k, error_k, control_k): the state at t_k before
// physics step k, the command of that step, and the error and effort the PID computed from that
// state (control_toolbox's error: shortest angle for continuous joints, targets clamped).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "env/sim/arm_model.h"
#include "env/sim/env_config.h"

namespace armenv::tune {

struct JointCurve {
  std::string joint;
  std::vector<double> time;      // s (n)
  std::vector<double> command;   // rad or m (n)
  std::vector<double> position;  // rad or m (n)
  std::vector<double> error;     // rad or m (n)
  std::vector<double> control;   // N·m or N (n)
};

// (arm with gains (any control period), step sequence, duration s) => one curve per actuated
// joint, from the model's qpos0 at rest. Runs its own Env at control period = timestep. Throws
// std::invalid_argument for a model without gains, an empty sequence or a bad duration;
// std::runtime_error when the simulation diverges (naming the time).
[[nodiscard]] std::vector<JointCurve> RecordCurves(
    const std::string& mjcf_xml, const std::string& mjcf_name, const std::string& controllers_yaml,
    const sim::EnvConfig& config, const std::vector<sim::TrackStep>& steps, double duration);

// (curve, path) => CSV "time,command,position,error,control", numbers at round-trip precision
// (locale-independent). Throws std::runtime_error naming the file when it cannot be written.
void WriteCurveCsv(const JointCurve& curve, const std::string& path);

}  // namespace armenv::tune
