#include "env/sim/controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace armenv::sim {

void CheckControllerParams(const ArmPhysics& physics, const ControllerParams& params,
                           const std::string& what) {
  const auto& joints = physics.joints;
  const size_t nu = joints.size();
  auto check_count = [&](size_t n, const char* name) {
    if (n != 0 && n != nu) {
      throw std::invalid_argument(what + ": " + name + ": expected " + std::to_string(nu) +
                                  " joints, got " + std::to_string(n));
    }
  };
  check_count(params.gains.size(), "gains");
  check_count(params.actuator_lag.size(), "actuator_lag");
  check_count(params.no_load_speed.size(), "no_load_speed");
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
  for (size_t k = 0; k < params.no_load_speed.size(); ++k) {
    const double w0 = params.no_load_speed[k];
    if (std::isnan(w0) || w0 < 0) {
      throw std::invalid_argument(what + ": joint '" + joints[k].name +
                                  "': no-load speed must be >= 0 (0 or inf: no limit)");
    }
    const bool limited = w0 > 0 && std::isfinite(w0);
    if (limited && !(std::isfinite(joints[k].effort_low) && std::isfinite(joints[k].effort_high))) {
      throw std::invalid_argument(what + ": joint '" + joints[k].name +
                                  "': a torque-speed limit needs finite effort limits");
    }
  }
  if (std::isnan(params.gripper_speed) || params.gripper_speed < 0) {
    throw std::invalid_argument(what + ": gripper speed must be >= 0 m/s (0 or inf: no limit)");
  }
  if (params.action_delay < 0 || params.action_delay > kMaxActionDelay) {
    throw std::invalid_argument(what + ": action delay must be 0.." +
                                std::to_string(kMaxActionDelay) + " control steps, got " +
                                std::to_string(params.action_delay));
  }
}

Controller::Controller(const ArmPhysics& physics, ControllerParams params) {
  const int nu = physics.nu();
  pid_.assign(nu, PidState());
  lagged_.assign(nu, 0.0);
  lag_factor_.assign(nu, 0.0);
  speed_limit_.assign(nu, 0.0);
  effort_low_.resize(nu);
  effort_high_.resize(nu);
  for (int k = 0; k < nu; ++k) {
    effort_low_[k] = physics.joints[k].effort_low;
    effort_high_[k] = physics.joints[k].effort_high;
  }
  SetParams(physics, std::move(params));
}

void Controller::SetParams(const ArmPhysics& physics, ControllerParams params) {
  CheckControllerParams(physics, params, "controller");
  params_ = std::move(params);
  Refresh(physics);
  Restart();
}

void Controller::Refresh(const ArmPhysics& physics) {
  const double dt = physics.mj()->opt.timestep;
  for (size_t k = 0; k < lag_factor_.size(); ++k) {
    const double tau = params_.actuator_lag.empty() ? 0 : params_.actuator_lag[k];
    lag_factor_[k] = tau > 0 ? -std::expm1(-dt / tau) : 0;
    const double w0 = params_.no_load_speed.empty() ? 0 : params_.no_load_speed[k];
    speed_limit_[k] = w0 > 0 && std::isfinite(w0) ? w0 : 0;
  }
  const double v = params_.gripper_speed;
  gripper_step_ = physics.gripper >= 0 && v > 0 && std::isfinite(v) ? v * dt : 0;
}

void Controller::Restart() {
  RestartPid();
  lag_started_ = false;
}

void Controller::RestartPid() {
  std::fill(pid_.begin(), pid_.end(), PidState());
  gripper_started_ = false;
}

void Controller::StartActuators(const double* effort) {
  std::copy(effort, effort + lagged_.size(), lagged_.begin());
  lag_started_ = true;
}

void Controller::SetEffortLimits(const double* low, const double* high) {
  std::copy(low, low + effort_low_.size(), effort_low_.begin());
  std::copy(high, high + effort_high_.size(), effort_high_.begin());
}

void Controller::Substep(const ArmPhysics& physics, mjData* d, bool position, const double* command,
                         double* effort, double* pid_error, const double* feedforward) {
  const auto& joints = physics.joints;
  const int nu = static_cast<int>(joints.size());
  const double dt = physics.mj()->opt.timestep;
  for (int k = 0; k < nu; ++k) {
    const ActuatedJoint& j = joints[k];
    double u = command[k];
    if (position) {
      double target = command[k];
      // the gripper's motion profile: its target approaches the command at the finger's speed
      if (k == physics.gripper && gripper_step_ > 0) {
        if (!gripper_started_) gripper_target_ = d->qpos[j.qpos_adr];
        gripper_started_ = true;
        gripper_target_ += std::clamp(target - gripper_target_, -gripper_step_, gripper_step_);
        target = gripper_target_;
      }
      const double error = JointError(j, d->qpos[j.qpos_adr], target);
      u = PidUpdate(params_.gains[k], error, dt, &pid_[k]);
      // feed-forward of the bias force mj_step1 just computed for this state
      if (params_.gravity_compensation) u += d->qfrc_bias[j.dof_adr];
      if (feedforward) u += feedforward[k];
      pid_error[k] = std::isfinite(error) ? error : 0.0;
    }
    // the effort clamp (torque commands come clipped to the nominal limits already)
    u = std::isfinite(u) ? std::clamp(u, effort_low_[k], effort_high_[k]) : 0.0;
    // the actuator's lag, after the clamp (the drive limits its input)
    if (lag_factor_[k] > 0) {
      lagged_[k] = lag_started_ ? lagged_[k] + lag_factor_[k] * (u - lagged_[k]) : u;
      u = lagged_[k];
    }
    // the motor's torque-speed envelope at this substep's velocity
    if (speed_limit_[k] > 0) {
      u = TorqueSpeedLimit(u, d->qvel[j.dof_adr], effort_low_[k], effort_high_[k], speed_limit_[k]);
    }
    d->ctrl[j.actuator_id] = u;
    effort[k] = u;
  }
  lag_started_ = true;
}

}  // namespace armenv::sim
