// A linear SISO plant given by its transfer function N(s)/D(s), simulated numerically (RK4 on
// its controllable canonical state space), for testing the tuner against closed forms:
// 1/(s+1)^3 has Ku = 8, Tu = 2π/√3 under P control. The controller of a closed-loop experiment
// runs in continuous time inside the integrator (the derivative acts on the measured output
// after the step, so the step itself gives no impulse), so results match continuous theory.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "env/tune/loop_plant.h"

namespace armenv::tune {

class LinearPlant : public LoopPlant {
 public:
  // (numerator and denominator coefficients, highest power first, sample time s, RK4 substeps
  //  per sample, effort limit) => plant. Throws std::invalid_argument unless the plant is
  //  strictly proper (deg N < deg D), the leading denominator coefficient is non-zero, all
  //  coefficients are finite, sample_time > 0, substeps >= 1.
  LinearPlant(std::vector<double> numerator, std::vector<double> denominator, double sample_time,
              int substeps = 10, double effort_limit = std::numeric_limits<double>::infinity());

  std::string Name() const override { return "linear plant"; }
  double SampleTime() const override { return sample_time_; }
  double OperatingPoint() const override { return 0; }
  double EffortLimit() const override { return effort_limit_; }
  Response OpenLoopStep(double du, double duration) override;
  Response ClosedLoopStep(const LoopGains& gains, double amplitude, double duration) override;

  // the number of experiments run so far
  int experiments() const { return experiments_; }

 private:
  Response Run(const LoopGains* gains, double value, double duration);

  Eigen::MatrixXd a_;     // (n x n)
  Eigen::VectorXd b_;     // (n)
  Eigen::RowVectorXd c_;  // (n)
  double sample_time_;
  int substeps_;
  double effort_limit_;
  int experiments_ = 0;
};

}  // namespace armenv::tune
