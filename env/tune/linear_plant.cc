#include "env/tune/linear_plant.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace armenv::tune {
namespace {

// a record grows larger than this => the experiment diverged
constexpr double kDivergence = 1e12;

}  // namespace

LinearPlant::LinearPlant(std::vector<double> numerator, std::vector<double> denominator,
                         double sample_time, int substeps, double effort_limit)
    : sample_time_(sample_time), substeps_(substeps), effort_limit_(effort_limit) {
  // strip leading zeros of the numerator
  while (numerator.size() > 1 && numerator.front() == 0) numerator.erase(numerator.begin());
  if (denominator.empty() || denominator.front() == 0) {
    throw std::invalid_argument("linear plant: the leading denominator coefficient is zero");
  }
  if (numerator.empty() || numerator.size() >= denominator.size()) {
    throw std::invalid_argument("linear plant: expected a strictly proper transfer function");
  }
  for (double v : numerator) {
    if (!std::isfinite(v)) throw std::invalid_argument("linear plant: non-finite numerator");
  }
  for (double v : denominator) {
    if (!std::isfinite(v)) throw std::invalid_argument("linear plant: non-finite denominator");
  }
  if (!(sample_time > 0) || !std::isfinite(sample_time) || substeps < 1 || !(effort_limit > 0)) {
    throw std::invalid_argument("linear plant: bad sample time, substeps or effort limit");
  }

  // controllable canonical form of N(s)/D(s) with D monic
  const int n = static_cast<int>(denominator.size()) - 1;
  const double lead = denominator.front();
  a_ = Eigen::MatrixXd::Zero(n, n);
  for (int r = 0; r + 1 < n; ++r) a_(r, r + 1) = 1;
  for (int k = 0; k < n; ++k) a_(n - 1, k) = -denominator[n - k] / lead;
  b_ = Eigen::VectorXd::Zero(n);
  b_(n - 1) = 1;
  c_ = Eigen::RowVectorXd::Zero(n);
  const int m = static_cast<int>(numerator.size());
  for (int k = 0; k < m; ++k) c_(k) = numerator[m - 1 - k] / lead;
}

Response LinearPlant::OpenLoopStep(double du, double duration) {
  return Run(nullptr, du, duration);
}

Response LinearPlant::ClosedLoopStep(const LoopGains& gains, double amplitude, double duration) {
  return Run(&gains, amplitude, duration);
}

Response LinearPlant::Run(const LoopGains* gains, double value, double duration) {
  if (!(duration > 0) || !std::isfinite(duration) || !std::isfinite(value)) {
    throw std::invalid_argument("linear plant: duration must be > 0 and the step finite");
  }
  ++experiments_;
  const int n = static_cast<int>(a_.rows());
  const double beta = c_.dot(b_);  // C B, non-zero for relative degree 1
  const double i_limit = gains ? std::abs(gains->i_clamp) : 0;
  const double i_state_limit =
      gains && gains->i != 0 ? i_limit / std::abs(gains->i) : 0;  // antiwindup bound on ∫e

  // the input at state (x, integral s)
  auto input = [&](const Eigen::VectorXd& x, double s) {
    double u;
    if (!gains) {
      u = value;
    } else {
      const double e = value - c_.dot(x);
      const double i_term = std::clamp(gains->i * s, -i_limit, i_limit);
      u = (gains->p * e + i_term - gains->d * c_.dot(a_ * x)) / (1 + gains->d * beta);
    }
    return std::clamp(u, -effort_limit_, effort_limit_);
  };
  // the derivative of (x, s)
  auto deriv = [&](const Eigen::VectorXd& x, double s, Eigen::VectorXd* dx, double* ds) {
    const double u = input(x, s);
    *dx = a_ * x + b_ * u;
    const double e = value - c_.dot(x);
    *ds = e;
    if (gains && gains->antiwindup && std::abs(s) >= i_state_limit && s * e > 0) *ds = 0;
  };

  Response r;
  const int samples = static_cast<int>(std::floor(duration / sample_time_ + 1e-9));
  r.time.reserve(samples + 1);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n), k1, k2, k3, k4;
  double s = 0, s1, s2, s3, s4;
  const double h = sample_time_ / substeps_;
  for (int k = 0; k <= samples; ++k) {
    // record the sample
    const double y = c_.dot(x);
    r.time.push_back(k * sample_time_);
    r.command.push_back(gains ? value : 0);
    r.output.push_back(y);
    r.control.push_back(input(x, s));
    if (!std::isfinite(y) || std::abs(y) > kDivergence) {
      r.diverged = true;
      r.note = "the output diverged";
      break;
    }
    if (k == samples) break;
    // RK4 over one sample
    for (int j = 0; j < substeps_; ++j) {
      deriv(x, s, &k1, &s1);
      deriv(x + 0.5 * h * k1, s + 0.5 * h * s1, &k2, &s2);
      deriv(x + 0.5 * h * k2, s + 0.5 * h * s2, &k3, &s3);
      deriv(x + h * k3, s + h * s3, &k4, &s4);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      s += h / 6 * (s1 + 2 * s2 + 2 * s3 + s4);
      if (gains && gains->antiwindup) s = std::clamp(s, -i_state_limit, i_state_limit);
    }
  }
  return r;
}

}  // namespace armenv::tune
