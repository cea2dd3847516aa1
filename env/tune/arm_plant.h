// One joint of a MuJoCo arm as a LoopPlant, run through the environment of env/sim (its Env,
// its PID with control_toolbox's rules, its effort clamps), recording at the physics rate
// (control period = timestep, so every env step is one physics step).
//
// Operating point: every joint starts at rest at `operating_point` (default the model's qpos0).
//   - Closed loop (ClosedLoopStep): position mode. The tested joint runs the experiment's gains,
//     every other joint is held at its operating point by its own controller (the starting
//     gains: the controllers YAML or the MJCF numerics). The arm first settles for
//     `settle_time` s on the operating point, then the tested joint's target steps by the
//     amplitude (clamped to the joint range); the record starts at the step. As under
//     ros_control there is no gravity feed-forward: gravity sag is part of the static error.
//     The experiment's gains run on the one compiled starting model: the env's controller
//     parameters are replaced (sim::Env::SetController), the MJCF is not compiled again.
//   - Open loop (OpenLoopStep): torque mode. Every joint gets the torque that holds the
//     operating point against gravity (qfrc_bias at rest, from MuJoCo); the other joints add their
//     own PID (control_toolbox update, sim::PidUpdate) towards the operating point; the tested
//     joint adds the step du and an inner velocity damping -inner_damping · q̇ (see below). The
//     record stops early when the joint moves more than `max_excursion` or nears its range.
// Why inner damping: an arm joint is a nearly undamped double integrator (the paper arm has
// J ≈ 10..500 kg·m² against a joint damping of 1 N·m·s/rad), whose torque step response is a
// parabola without an inflection point, so the S-curve method cannot apply to it. With a
// velocity loop closed around it (as motor drives do) it becomes an integrating process with lag
// J / (b + D), which the reaction-rate form of Table 3 handles; the tuned derivative gain is
// then inner_damping + Kp·Td.
// Actuator lag: with `actuator_lag` τ > 0 the tested joint's torque is the controller's output
// (PID, hold, step, inner damping, after the effort clamp) through a first-order lag
// 1 / (τ s + 1), as a servo drive adds, discretised exactly for an input held over each physics
// step: y_k = y_(k-1) + (1 - e^(-dt/τ)) (u_k - y_(k-1)), applied at step k (so τ -> 0 is the loop
// without lag). The filter starts at the torque of the starting state (the hold torque in the open
// loop, the controller's first output in the closed loop). Only the tested joint lags: the held
// joints keep their starting gains, which need not be stable behind a lag. The closed loop then
// runs the env in position mode with the lag in the env's controller (sim::Controller's "PID
// behind an actuator lag"; tested: the records agree as τ -> 0). Why a rigid joint needs it: P-only
// control of J s² + b s has no finite ultimate gain. With the lag, and b = b_j + D (b_j the joint's
// own damping, D the inner damping, which is part of the controller's output and so lags too), the
// loop J τ s³ + (J + b_j τ) s² + b s + K is marginal at Ku = b (J + b_j τ) / (J τ), with
// ωu = √(b / (J τ)) (docs/tuning.md; tests/env/tune_lag_test.cc).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "env/sim/arm_model.h"
#include "env/tune/loop_plant.h"
#include "mjcf/controllers/ros_controllers.h"

namespace armenv::tune {

struct ArmPlantOptions {
  std::vector<double> operating_point;  // (nq) rad or m; empty = the model's qpos0
  double settle_time = 1.0;             // s of holding before a closed-loop step
  double inner_damping = 0;             // N·m·s/rad on the tested joint in the open-loop test
  double max_excursion = 1.0;           // rad (m): an open-loop record stops beyond this
  double actuator_lag = 0;              // s, time constant τ of the tested joint's actuator
  // the seed of every experiment's env reset: with a randomize section in the config it picks
  // the drawn arm (samples.h), otherwise it changes nothing
  uint64_t reset_seed = 0;
};

class ArmPlant : public LoopPlant {
 public:
  // (MJCF text, its name for messages, the starting controllers (one per actuated joint), the
  //  env config (timestep used; control_period is set to it), tested joint name, options) =>
  // plant. Throws std::invalid_argument naming the joint when it is not actuated, and whatever
  // ArmModel throws for the model.
  ArmPlant(std::string mjcf_xml, std::string mjcf_name, ControllersConfig controllers,
           const sim::EnvConfig& config, const std::string& joint, ArmPlantOptions options);

  std::string Name() const override { return "joint " + joint_; }
  double SampleTime() const override { return config_.timestep; }
  double OperatingPoint() const override;
  double EffortLimit() const override;
  double HoldEffort() const override { return hold_[index_]; }
  Response OpenLoopStep(double du, double duration) override;
  Response ClosedLoopStep(const LoopGains& gains, double amplitude, double duration) override;

  // the starting model (the controllers as given)
  const sim::ArmModel& arm() const { return *base_; }
  int joint_index() const { return index_; }
  // (seed) => the experiments from now on reset with it (the drawn arm of a randomised config)
  void set_reset_seed(uint64_t seed) { options_.reset_seed = seed; }
  // the starting gains of the tested joint
  const PidGains& start_gains() const;
  // (gains of the tested joint) => the controllers with those gains for it
  ControllersConfig WithGains(const PidGains& gains) const;

 private:
  std::string mjcf_xml_;
  std::string mjcf_name_;
  ControllersConfig controllers_;
  sim::EnvConfig config_;
  std::string joint_;
  ArmPlantOptions options_;
  std::shared_ptr<const sim::ArmModel> base_;
  int index_ = -1;               // actuator index of the tested joint
  int controller_ = -1;          // its index in controllers_.position_controllers
  std::vector<double> qpos_op_;  // (nq) operating point
  std::vector<double> hold_;     // (nu) ctrl that holds the operating point at rest
};

// (gains) => LoopGains with a symmetric clamp max(|i_clamp_min|, i_clamp_max)
[[nodiscard]] LoopGains ToLoopGains(const PidGains& g);
// (loop gains) => PidGains with the clamp [-i_clamp, i_clamp]
[[nodiscard]] PidGains ToPidGains(const LoopGains& g);

}  // namespace armenv::tune

namespace armenv::tune {

// (MJCF path, controllers YAML path or "") => the controllers every ArmPlant of that model
// starts from: the YAML when given (checked against the model's joints), else one
// `jointN_position_controller` per actuated joint (N = actuator index + 1, as in Table 6) with
// the MJCF's armenv_pid_* gains and a joint_state_controller at the MJCF's armenv_publish_rate
// (50 Hz when absent). Throws ControllersError / std::invalid_argument / MujocoError naming the
// file when the model has no gains for some joint.
[[nodiscard]] ControllersConfig StartingControllers(const std::string& mjcf_path,
                                                    const std::string& controllers_path);

}  // namespace armenv::tune
