#include "env/sim/controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace armenv::sim {

void CheckControllerParams(const ArmPhysics& physics, const ControllerParams& params,
                           const std::string& what) {
  const auto& joints = physics.joints;
  const size_t nu = joints.size();
  if (!params.gains.empty() && params.gains.size() != nu) {
    throw std::invalid_argument(what + ": gains: expected " + std::to_string(nu) + " joints, got " +
                                std::to_string(params.gains.size()));
  }
  if (!params.actuator_lag.empty() && params.actuator_lag.size() != nu) {
    throw std::invalid_argument(what + ": actuator_lag: expected " + std::to_string(nu) +
                                " joints, got " + std::to_string(params.actuator_lag.size()));
  }
  for (size_t k = 0; k < params.gains.size(); ++k) {
    CheckPidGains(params.gains[k], what + ": joint '" + joints[k].name + "'");
  }
  for (size_t k = 0; k < params.actuator_lag.size(); ++k) {
    const double tau = params.actuator_lag[k];
    if (!std::isfinite(tau) || tau < 0) {
      throw std::invalid_argument(what + ": joint '" + joints[k].name +
                                  "': actuator lag must be a finite time constant >= 0 s");
    }
  }
}

Controller::Controller(const ArmPhysics& physics, ControllerParams params) {
  const int nu = physics.nu();
  pid_.assign(nu, PidState());
  lagged_.assign(nu, 0.0);
  lag_factor_.assign(nu, 0.0);
  SetParams(physics, std::move(params));
}

void Controller::SetParams(const ArmPhysics& physics, ControllerParams params) {
  CheckControllerParams(physics, params, "controller");
  params_ = std::move(params);
  const double dt = physics.mj()->opt.timestep;
  for (size_t k = 0; k < lag_factor_.size(); ++k) {
    const double tau = params_.actuator_lag.empty() ? 0 : params_.actuator_lag[k];
    lag_factor_[k] = tau > 0 ? -std::expm1(-dt / tau) : 0;
  }
  Restart();
}

void Controller::Restart() {
  std::fill(pid_.begin(), pid_.end(), PidState());
  lag_started_ = false;
}

void Controller::Substep(const ArmPhysics& physics, mjData* d, bool position, const double* command,
                         double* effort, double* pid_error) {
  const auto& joints = physics.joints;
  const int nu = static_cast<int>(joints.size());
  const double dt = physics.mj()->opt.timestep;
  for (int k = 0; k < nu; ++k) {
    const ActuatedJoint& j = joints[k];
    double u = command[k];
    if (position) {
      const double error = JointError(j, d->qpos[j.qpos_adr], command[k]);
      u = PidUpdate(params_.gains[k], error, dt, &pid_[k]);
      // feed-forward of the bias force mj_step1 just computed for this state
      if (params_.gravity_compensation) u += d->qfrc_bias[j.dof_adr];
      pid_error[k] = std::isfinite(error) ? error : 0.0;
      u = std::isfinite(u) ? std::clamp(u, j.effort_low, j.effort_high) : 0.0;
      // the actuator's lag, after the clamp (the drive limits its input)
      if (lag_factor_[k] > 0) {
        lagged_[k] = lag_started_ ? lagged_[k] + lag_factor_[k] * (u - lagged_[k]) : u;
        u = lagged_[k];
      }
    }
    d->ctrl[j.actuator_id] = u;
    effort[k] = u;
  }
  if (position) lag_started_ = true;
}

}  // namespace armenv::sim
