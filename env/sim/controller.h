// The Controller seam: what turns an action into ctrl on every physics substep, and the
// actuators' own dynamics behind it.
//
// ControllerParams are the controller's constants (the PID gains per actuated joint, the
// actuator model per joint, the gravity feed-forward). ArmModel holds the model's defaults
// (controllers YAML or MJCF numerics, the env config's `actuators:`); every Env starts from them
// and may replace them (Env::SetController) without recompiling the MJCF: `armenv tune` runs each
// experiment's gains on one compiled model that way. The Controller is per env (its PID
// integrators, lag states and effort limits are per-env data, Drake's context) and runs once per
// substep between mj_step1 and mj_step2. Per joint k, in this order:
//   0. a gripper's finger (ArmPhysics::gripper) in position modes: its PID target moves toward
//      the command by at most gripper_speed x timestep a substep, from where the finger was at
//      the episode's (or the position mode's) first substep: the motion profile a real
//      gripper's own controller runs (a Robotiq 2F-85 closes at 20-150 mm/s, a Franka Hand at
//      up to 0.1 m/s), so a close from fully open arrives at that speed instead of slamming
//      the pads through a thin object at metres per second;
//   1. the effort u: the command itself (torque modes), or control_toolbox's PID on
//      JointError(q, target) (position modes), plus qfrc_bias with gravity_compensation;
//   2. the effort clamp to the joint's effort limits [low, high] (a non-finite effort becomes 0);
//   3. the actuator lag (actuator_lag[k] = τ > 0), a first-order lag 1 / (τ s + 1) discretised
//      exactly for an input held over one timestep dt: y = y + (1 - e^(-dt/τ)) (u - y); after
//      Restart the first substep applies u itself (the filter starts at the first output), or
//      the filter starts where StartActuators put it;
//   4. the torque-speed limit (no_load_speed[k] = ω0 > 0), a DC motor's envelope: driving in the
//      direction of the joint velocity ω (u ω > 0) the effort is at most the limit times
//      max(0, 1 - |ω| / ω0) (stall effort at rest, none at the no-load speed); braking (u ω <= 0)
//      keeps the full limit. ω is the qvel of the substep's state.
// The action delay (action_delay, whole control steps) is the env's (Env::Step): the command a
// step applies is the one given action_delay steps earlier. Every step runs the same code in
// Env and in `armenv tune` (env/tune/arm_plant.h drives the real Env). Substep allocates nothing.
#pragma once

#include <mujoco/mujoco.h>

#include <cmath>
#include <string>
#include <vector>

#include "env/sim/arm_physics.h"
#include "env/sim/pid.h"

namespace armenv::sim {

// the largest action delay, control steps (the delay line is nu x delay values)
inline constexpr int kMaxActionDelay = 1000;

struct ControllerParams {
  std::vector<PidGains> gains;       // (nu) PID gains per actuated joint; empty = none
  std::vector<double> actuator_lag;  // (nu) s, lag time constant τ per joint; empty = no lag
  // (nu) rad/s or m/s, the no-load speed ω0 of the torque-speed limit per joint; empty, 0 or
  // +inf = no limit. Needs finite effort limits on that joint.
  std::vector<double> no_load_speed;
  int action_delay = 0;               // control steps between an action and its application
  bool gravity_compensation = false;  // position modes: add qfrc_bias to the PID's effort
  // m/s, the gripper finger's speed limit (step 0 above): the MJCF's finger velocity limit
  // (numeric armenv_velocity_limit_FINGER, the spec's end_effector.limits.velocity) unless the
  // env config's gripper_speed replaces it; 0 or +inf = no limit; unused without a gripper
  double gripper_speed = 0;
};

// (physics, params, what) => nothing; throws std::invalid_argument naming `what` and the joint
// for gains, lags or speeds of the wrong count, bad gains (CheckPidGains), a lag < 0 or not
// finite, a no-load speed < 0 or NaN or on a joint without finite effort limits, or an action
// delay outside [0, kMaxActionDelay]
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

  // PID integrators zeroed and lags restarted (an episode start)
  void Restart();
  // PID integrators zeroed, the actuators untouched (a switch to a position mode)
  void RestartPid();
  // (effort (nu)) => every lag's output is `effort`, as if it had been applied at rest (the
  // filter continues from there instead of from its first input)
  void StartActuators(const double* effort);

  // (physics, data after mj_step1, position mode?, command (nu): targets or torques) =>
  // ctrl written; effort (nu) the applied ctrl, pid_error (nu) written in position modes.
  // feedforward (nu, N·m or N, or nullptr): added to the PID's effort before the clamp in
  // position modes (the IK reference's inverse-dynamics term, Env::Step)
  void Substep(const ArmPhysics& physics, mjData* d, bool position, const double* command,
               double* effort, double* pid_error, const double* feedforward = nullptr);

  const std::vector<PidState>& pid_states() const { return pid_; }

  // the per-env effort limits (nu), the physics' unless SetEffortLimits changed them
  const std::vector<double>& effort_low() const { return effort_low_; }
  const std::vector<double>& effort_high() const { return effort_high_; }
  // (low (nu), high (nu)) => the limits of the effort clamp; no allocation (randomisation)
  void SetEffortLimits(const double* low, const double* high);
  // the gains and actuator parameters in place (same sizes; randomisation); call Refresh after
  ControllerParams& mutable_params() { return params_; }
  // (physics) => the lag factors of the current lags; no allocation
  void Refresh(const ArmPhysics& physics);

 private:
  ControllerParams params_;
  std::vector<double> lag_factor_;   // (nu) 1 - e^(-dt/τ), 0 without a lag
  std::vector<double> speed_limit_;  // (nu) ω0, 0 without a torque-speed limit
  std::vector<double> effort_low_;   // (nu) effort clamp
  std::vector<double> effort_high_;  // (nu)
  std::vector<PidState> pid_;        // (nu)
  std::vector<double> lagged_;       // (nu) the lags' outputs
  bool lag_started_ = false;
  double gripper_step_ = 0;       // m a substep the finger's target may move, 0 = no limit
  double gripper_target_ = 0;     // m, the finger's rate-limited PID target
  bool gripper_started_ = false;  // gripper_target_ holds a target (else the next substep
                                  // starts it at the finger's position)
};

// (effort u, joint velocity ω, effort limits, no-load speed ω0 > 0) => the effort the
// torque-speed limit lets through (see Controller, step 4)
inline double TorqueSpeedLimit(double u, double velocity, double low, double high,
                               double no_load_speed) {
  const double available = 1.0 - std::abs(velocity) / no_load_speed;
  const double factor = available > 0 ? available : 0.0;
  if (u > 0 && velocity > 0) return u < high * factor ? u : high * factor;
  if (u < 0 && velocity < 0) return u > low * factor ? u : low * factor;
  return u;
}

}  // namespace armenv::sim
