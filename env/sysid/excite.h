// Excitation trajectories for system identification (`armenv sysid excite`): per joint a finite
// Fourier series (Swevers et al. 1997)
//
//   q_k(t) = q_start_k + sum_l [a_kl sin(w l t) + b_kl (1 - cos(w l t))] / (w l),  w = 2 pi / T
//   qd_k(t) = sum_l a_kl cos(w l t) + b_kl sin(w l t)
//
// which is T-periodic and, with sum_l a_kl = 0 and sum_l l b_kl = 0 (enforced on the first
// harmonic), starts and ends every period at rest (q = q_start, qd = 0, qdd = 0): an env reset to
// q_start can follow it from its first step.
//
// The design (DesignExcitation) is a random search followed by coordinate descent on the
// condition number of the base regressor stacked over one period:
//   1. draw `candidates` coefficient sets, a_kl, b_kl uniform in [-1, 1] / l; scale each
//      joint's series to the largest amplitude within its position range (less the margin) and
//      velocity limit (times velocity_fraction); shrink all amplitudes by 0.8 until the model's
//      inverse-dynamics torque (rigid body, damping, Coulomb) stays within effort_fraction of
//      every effort limit; refuse the candidate if a sampled pose is in contact (ContactCheck);
//   2. keep the best; then `refine_iterations` times redraw one joint's coefficients and keep the
//      change when it lowers the condition number and stays feasible.
// The condition number is that of the base regressor (regressor.h) over samples_per_period
// states of one period, each column scaled to unit norm (so it measures how independent the
// columns are, not their units). The first feasible random draw is kept as the baseline: the
// design must beat it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "env/dynamics/dynamics.h"
#include "env/dynamics/regressor.h"

namespace armenv::sysid {

struct FourierTrajectory {
  double period = 10;       // T, s
  Eigen::VectorXd q_start;  // (nv) rad (m): where every period starts and ends
  Eigen::MatrixXd a, b;     // (nv x harmonics) rad/s
  int harmonics() const { return static_cast<int>(a.cols()); }
  // (t in s) => q, qd, qdd (nv each)
  void Evaluate(double t, Eigen::VectorXd* q, Eigen::VectorXd* qd, Eigen::VectorXd* qdd) const;
};

struct ExciteOptions {
  double period = 10;  // s
  int harmonics = 5;
  int samples_per_period = 100;    // states of the condition number and the limit checks
  double position_margin = 0.05;   // fraction of each joint range kept free at both ends
  double velocity_fraction = 0.8;  // of each velocity limit (or of 2 rad/s when none is given)
  double effort_fraction = 0.7;    // of each effort limit (PID tracking needs the rest)
  int candidates = 200;            // random draws
  int refine_iterations = 300;     // coordinate-descent steps
  uint64_t seed = 0;
};

// (q (nv)) => true when the arm at q is in contact (with itself or the scene)
using ContactCheck = std::function<bool(const Eigen::VectorXd&)>;

struct ExciteResult {
  FourierTrajectory trajectory;
  double condition = 0;         // of the designed trajectory
  double random_condition = 0;  // of the first feasible random draw (the baseline)
  int evaluated = 0;            // candidates evaluated (feasible or not)
  int feasible = 0;
  // peaks over the sampled period, as fractions of each joint's limit (nv each): position
  // (distance from the range's middle over its half-width; 0 for continuous joints), velocity,
  // model effort
  Eigen::VectorXd position_peak, velocity_peak, effort_peak;
};

// (model, its base parameters, trajectory, samples per period) => the condition number of the
// column-normalised stacked base regressor over one period
double TrajectoryCondition(const dynamics::Model& model, const dynamics::BaseParameters& base,
                           const FourierTrajectory& trajectory, int samples);

// (model with its limits and dynamics, base parameters, start pose (nv), options, contact check
// or null) => the design. Throws std::invalid_argument for bad options or a start pose outside
// the limits, std::runtime_error when no random draw is feasible (naming the limit that failed
// most often).
ExciteResult DesignExcitation(const dynamics::Model& model, const dynamics::BaseParameters& base,
                              const Eigen::VectorXd& q_start, const ExciteOptions& options,
                              const ContactCheck& in_contact);

}  // namespace armenv::sysid
