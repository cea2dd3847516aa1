// The Controller seam: what turns an action into ctrl on every physics substep.
//
// ControllerParams are the controller's constants (the PID gains per actuated joint, an optional
// first-order actuator lag per joint, the gravity feed-forward). ArmModel holds the model's
// defaults (controllers YAML or MJCF numerics); every Env starts from them and may replace them
// (Env::SetController) without recompiling the MJCF: `armenv tune` runs each experiment's gains
// on one compiled model that way. The Controller is per env (its PID integrators and lag states
// are per-env data, Drake's context) and runs once per substep between mj_step1 and mj_step2:
//   - raw torque (torque modes): ctrl = the command;
//   - PID (position modes): control_toolbox's PID on JointError(q, target), plus qfrc_bias with
//     gravity_compensation, clamped to the effort limits (a non-finite effort becomes 0);
//   - PID behind an actuator lag (position modes, actuator_lag[k] = τ > 0): joint k's clamped
//     PID output passes a first-order lag 1 / (τ s + 1), discretised exactly for an input held
//     over one timestep dt: y = y + (1 - e^(-dt/τ)) (u - y); the first substep after a restart
//     applies u itself (the filter starts at the controller's first output).
// Substep allocates nothing.
#pragma once

#include <mujoco/mujoco.h>

#include <string>
#include <vector>

#include "env/sim/arm_physics.h"
#include "env/sim/pid.h"

namespace armenv::sim {

struct ControllerParams {
  std::vector<PidGains> gains;        // (nu) PID gains per actuated joint; empty = none
  std::vector<double> actuator_lag;   // (nu) s, lag time constant τ per joint; empty = no lag
  bool gravity_compensation = false;  // position modes: add qfrc_bias to the PID's effort
};

// (physics, params, what) => nothing; throws std::invalid_argument naming `what` and the joint
// for gains or lags of the wrong count, bad gains (CheckPidGains) or a lag < 0 or not finite
void CheckControllerParams(const ArmPhysics& physics, const ControllerParams& params,
                           const std::string& what);

class Controller {
 public:
  // (physics, params) => controller; params checked as CheckControllerParams does
  Controller(const ArmPhysics& physics, ControllerParams params);

  const ControllerParams& params() const { return params_; }
  bool has_gains() const { return !params_.gains.empty(); }
  // (params) => replaced (checked first; unchanged when they are refused); the states restart
  void SetParams(const ArmPhysics& physics, ControllerParams params);

  // PID integrators zeroed and lags restarted (an episode start, a switch to a position mode)
  void Restart();

  // (physics, data after mj_step1, position mode?, command (nu): targets or torques) =>
  // ctrl written; effort (nu) the applied ctrl, pid_error (nu) written in position modes
  void Substep(const ArmPhysics& physics, mjData* d, bool position, const double* command,
               double* effort, double* pid_error);

  const std::vector<PidState>& pid_states() const { return pid_; }

 private:
  ControllerParams params_;
  std::vector<double> lag_factor_;  // (nu) 1 - e^(-dt/τ), 0 without a lag
  std::vector<PidState> pid_;       // (nu)
  std::vector<double> lagged_;      // (nu) the lags' outputs
  bool lag_started_ = false;
};

}  // namespace armenv::sim
