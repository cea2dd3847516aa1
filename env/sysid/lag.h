// The actuator's lag and delay fitted to recorded torque commands and applied efforts
// (`armenv sysid fit` when the data has both).
//
// Model: the env's actuator stage (env/sim/controller.h), per joint k: the command c_t of
// control step t is the torque action given action_delay = d control steps earlier (0 before
// the first d steps, the env's empty delay line), clamped to the effort limits; over the step's
// physics substeps a first-order lag 1 / (tau s + 1) moves the applied effort y toward it,
// exactly for a held input, so after the control period h (however many substeps make it)
//   y_t = c_t + e^(-h / tau) (y_{t-1} - c_t),
// and tau = 0 means y_t = c_t. (A torque-speed limit, actuators.no_load_speed, is not modelled:
// fit data recorded without one, or where it does not bind.) The fit is an output-error fit (the
// model run on the commands alone, from the first recorded effort, its output compared with the
// recorded efforts), so white noise on the recorded efforts does not bias it as an equation-error
// regression would. For each delay 0..max_delay and each joint, tau minimises the squared output
// error (a grid over log tau, then golden-section search); the delay is the one of the smallest
// total error (each joint's normalised by its effort variance): the env has one action_delay for
// every joint. The standard error of tau comes from the Gauss-Newton information of the output
// error in the lag's factor b = 1 - e^(-h / tau), mapped by the delta method.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "env/sim/dataset.h"

namespace armenv::sysid {

// the longest time constant searched, s, and the shortest as a multiple of one control step
inline constexpr double kMaxLagTau = 5.0;
inline constexpr double kMinLagSteps = 0.05;

struct LagOptions {
  int max_delay = 10;  // control steps of action delay searched (0..max_delay)
};

struct JointLag {
  double tau = 0;           // s, the fitted time constant (0 = no measurable lag)
  double tau_se = 0;        // s, its standard error (+inf when the data cannot tell)
  int best_delay = 0;       // the delay this joint alone would choose, control steps
  double residual_rms = 0;  // N m, recorded - modelled effort at the chosen delay
  double no_lag_rms = 0;    // N m, recorded effort - (delayed) command: without any lag
  bool identified = false;  // relative standard error below kIdentifiedRelativeSe
};

struct LagFit {
  int delay = 0;                 // control steps, shared by all joints
  std::vector<JointLag> joints;  // (nu)
  std::vector<double> cost;      // (max_delay + 1) the total normalised error of each delay
  int steps = 0;                 // control steps fitted
  double seconds = 0;            // wall time of the fit
};

// (commands (T x nu) torque actions of steps 0..T-1 (N m), efforts (T x nu) the effort applied
// at the end of each step (N m), control period h s, effort limits low and high (nu), options)
// => the fit. Throws std::invalid_argument for sizes that differ, fewer than 10 steps or fewer
// than twice the delays searched, a non-finite value (naming step and joint), or h not > 0.
LagFit FitActuatorLag(const Eigen::MatrixXd& commands, const Eigen::MatrixXd& efforts,
                      double control_period, const Eigen::VectorXd& low,
                      const Eigen::VectorXd& high, const LagOptions& options = {});

// (episode, joints nv, effort limits low and high (nv), commands and efforts out) => "" with
// commands (T x nv, N m) and efforts (T x nv: observation row t + 1's effort, the one applied
// over step t) written when the episode has torque commands (action mode torque, or
// normalized_torque mapped onto the limits) for every joint and an effort field; otherwise one
// line saying why the lag fit cannot run on it (no commands, position targets, sizes).
std::string LagDataFromEpisode(const sim::RecordedEpisode& episode, int nv,
                               const Eigen::VectorXd& low, const Eigen::VectorXd& high,
                               Eigen::MatrixXd* commands, Eigen::MatrixXd* efforts);

}  // namespace armenv::sysid
