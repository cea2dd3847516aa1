// Identification of a model's inertial and joint parameters from recorded motion
// (`armenv sysid fit`).
//
// Data. An armenv-format rollout (env/sim/dataset.h): per control step the observation's `time`,
// `qpos`, `qvel` and `effort` (the torque the actuators applied over the step). Row t's effort
// acted on the state of row t-1 and took it to row t's, so the samples are
//   q = qpos[t-1], qd = qvel[t-1], qdd = (qvel[t] - qvel[t-1]) / dt, tau = effort[t],
// MuJoCo's (semi-implicit Euler) step exactly when the control period is one physics timestep
// (record with `control_period` = `timestep`; with more substeps per step the effort is only the
// last substep's and the fit is approximate). Then all four go through the same zero-phase
// low-pass filter: a 2nd-order Butterworth run forward and backward (filtfilt; 4th-order
// magnitude, no phase lag), its state started at the first sample and the series padded by odd
// reflection, and the first and last kEdgeTrim seconds dropped. cutoff 0 = no filter.
//
// Fit. tau = Y_b(q, qd, qdd) beta (regressor.h), the damping column taken at qd + dt qdd (the
// velocity at the end of the step: MuJoCo's Euler integrator treats damping implicitly; on a
// real arm the difference, d dt qdd, is far below the noise). Rows where |qd_k| < min_speed are
// dropped for joint k (the Coulomb term's sign is undefined there and MuJoCo's frictionloss is a
// soft constraint near rest). Weighted least squares in two passes: rows scaled by 1 / effort
// limit, then by 1 / the first pass's residual RMS of each joint (Gautier's weighting). Standard
// errors sigma^2 (A^T A)^-1 with sigma^2 = |residual|^2 / (rows - r). A data regressor of rank
// below r is refused, naming the base parameters the data cannot identify.
//
// Physical consistency: a constrained refit, not a projection of the estimate. First the
// prior (the spec's own parameters) is moved the least, in its own scale D, to reproduce
// beta_ls exactly; if that is physically consistent it is the answer. Otherwise each body's ten
// parameters are written in log-Cholesky coordinates of its pseudo-inertia (Rucker and Wensing
// 2022), J = [[tr(I)/2 1 - I, m c], [m c^T, m]] = U U^T with U upper triangular with a positive
// diagonal, which gives every mass > 0 and every inertia positive definite with the triangle
// inequality (J > 0 is exactly "some density realises it"), and each joint term as a square
// (>= 0). Levenberg-Marquardt then minimises
//   |F (beta(pi) - beta_ls)|^2 + |W D^-1 P (pi - pi_prior)|^2
// with F the information matrix's Cholesky factor (so the data term weighs each direction of
// beta by how well the data determine it) and P the projection on the null space of beta(pi):
// the prior only holds what the data cannot see, and never trades against the data. W is 1 on
// parameters that move no joint and 1e-4 on the others (consistency is then sought in the
// directions the data cannot see first). A body left on the boundary (its pseudo-inertia
// singular to 1e-6) is moved 1e-3 of the way to the prior's, so that it is strictly consistent.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "env/dynamics/model.h"
#include "env/dynamics/regressor.h"
#include "env/sim/dataset.h"

namespace armenv::sysid {

// seconds dropped at each end of a filtered record (the filter's start-up)
inline constexpr double kEdgeTrim = 0.1;
// a base parameter counts as well identified when its relative standard error is below
// kIdentifiedRelativeSe and its term carries at least kIdentifiedContribution of the torque (RMS
// over the data; smaller terms are numerically zero, however small their standard error)
inline constexpr double kIdentifiedRelativeSe = 0.05;
inline constexpr double kIdentifiedContribution = 1e-5;

// aligned samples of one record (N samples, nv joints)
struct Samples {
  double dt = 0;  // s
  // independent samples per sample: 1 unfiltered; after the low-pass 2 B dt, B its
  // noise-equivalent bandwidth (the filter correlates neighbouring residuals, so the standard
  // errors count only the independent ones)
  double independent = 1;
  Eigen::MatrixXd q, qd, qdd, tau;  // (N x nv) rad, rad/s, rad/s^2, N m
  int rows() const { return static_cast<int>(q.rows()); }
};

// (episode, joints nv, name for messages) => the raw aligned samples. Throws
// std::invalid_argument with one line naming `source` for: missing time/qpos/qvel/effort fields
// or sizes other than nv, fewer than 10 steps, a NaN or infinite value (naming the step and the
// field), time not increasing (a duplicated or out-of-order sample), a gap (a step more than
// 1.5x, or less than 0.5x, the median step).
Samples SamplesFromEpisode(const sim::RecordedEpisode& episode, int nv, const std::string& source);

// (episode, the prior model, name for messages) => "" when the episode's joint names are the
// model's, in order; a warning line when the episode carries none (a dataset written before the
// joint_names attribute: only the joint count is checked then). Throws std::invalid_argument
// with one line naming `source` and the first joint that differs (or both counts).
std::string CheckJointNames(const sim::RecordedEpisode& episode, const dynamics::Model& model,
                            const std::string& source);

// (samples, cutoff Hz (0 = none)) => the filtered and trimmed samples. Throws
// std::invalid_argument when the cutoff is not below the Nyquist frequency or too little remains.
Samples FilterSamples(const Samples& raw, double cutoff_hz);

// (samples, seconds > 0) => their first `seconds` (all of them when there are fewer): how much
// data a parameter needs is measured by fitting growing prefixes of one record (`sysid fit
// --seconds`); filtered samples are cut after the filter, so a prefix is filtered as the whole
// was. Throws std::invalid_argument for seconds <= 0 or not finite.
Samples FirstSeconds(const Samples& samples, double seconds);

struct FitOptions {
  double min_speed = 0.05;  // rad/s (m/s): rows of a slower joint are dropped
};

struct FitResult {
  dynamics::BaseParameters base;
  Eigen::VectorXd beta_ls;           // (r) weighted least squares
  Eigen::VectorXd beta_se;           // (r) its standard errors
  Eigen::VectorXd contribution;      // (r) RMS of each term over the RMS of the torques
  Eigen::VectorXd beta_prior;        // (r) of the prior model
  Eigen::VectorXd beta_fit;          // (r) of the consistent refit
  Eigen::VectorXd pi_prior;          // (13 nv)
  Eigen::VectorXd pi_fit;            // (13 nv) physically consistent
  std::vector<std::string> clamped;  // joint terms clamped to 0
  bool refit = false;            // the least-squares estimate was inconsistent: pi_fit is the refit
  int rows = 0;                  // equations used
  Eigen::VectorXd joint_weight;  // (nv) 1 / N m, the second pass's
  Eigen::VectorXd residual_rms;  // (nv) N m, tau - Y_b beta_ls per joint
  Eigen::VectorXd residual_rms_fit;    // (nv) N m, with the consistent refit's beta
  Eigen::VectorXd residual_rms_prior;  // (nv) N m, with the prior's beta
  double seconds = 0;                  // wall time of the fit
  double duration = 0;                 // s of data fitted (samples x dt)
  bool well_identified(int j) const;
};

// (episode, joints nv, qpos / qvel noise rad, rad/s, effort noise as a fraction of each joint's
// effort limit (nv), seed) => the episode with white Gaussian noise added to its qpos, qvel and
// effort fields (a real arm's encoders and torque sensors, for identifiability studies on
// simulated data); the same seed gives the same noise. Throws std::invalid_argument when a
// field is missing or has another size, or a level is negative or not finite.
void AddSensorNoise(sim::RecordedEpisode* episode, int nv, double qpos_noise, double qvel_noise,
                    double effort_fraction, const Eigen::VectorXd& effort_limit, uint64_t seed);

// (prior model, its armature (nv) or empty, samples, options) => the fit. Throws
// std::invalid_argument for too few equations, a rank-deficient data regressor (naming the
// base parameters that the data cannot identify), or data that only a body of vanishing mass
// would fit consistently (not this arm's).
FitResult FitParameters(const dynamics::Model& prior, const Eigen::VectorXd& prior_armature,
                        const Samples& samples, const FitOptions& options = {});

// (pi (13 nv)) => one line per body that breaks physical consistency (mass <= 0, pseudo-inertia
// not positive definite), empty when consistent
std::vector<std::string> ConsistencyProblems(const dynamics::Model& model,
                                             const Eigen::VectorXd& pi);

}  // namespace armenv::sysid
