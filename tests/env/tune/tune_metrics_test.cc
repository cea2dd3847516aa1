// Step metrics on analytic step responses: first order (closed forms), second order (closed-form
// overshoot and peak time; rise and settling times by root finding on the analytic function),
// a non-minimum-phase response, noise, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "env/tune/step_metrics.h"

namespace armenv::tune {
namespace {

constexpr double kDt = 1e-3;  // s, sample period of the synthetic records
// sampled, linearly interpolated crossings vs the exact ones: well under one sample
constexpr double kTimeTol = 2e-4;
// overshoot from the largest sample vs the continuous peak
constexpr double kOvershootTol = 1e-5;
// with ±0.5 % noise (and a median filter) the metrics move by about the noise
constexpr double kNoisyTimeTol = 0.03;        // s
constexpr double kNoisyOvershootTol = 0.006;  // fraction

struct Record {
  std::vector<double> t, y;
};

Record Sample(const std::function<double(double)>& f, double duration) {
  Record r;
  for (int k = 0; k * kDt <= duration + 1e-12; ++k) {
    r.t.push_back(k * kDt);
    r.y.push_back(f(k * kDt));
  }
  return r;
}

// (f, a, b, level) => t in [a, b] with f(t) = level, f(a) and f(b) on either side (bisection)
double Root(const std::function<double(double)>& f, double a, double b, double level) {
  double fa = f(a) - level;
  for (int k = 0; k < 200; ++k) {
    const double m = 0.5 * (a + b);
    const double fm = f(m) - level;
    if ((fm > 0) == (fa > 0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

TEST(TuneMetrics, FirstOrderClosedForms) {
  const double tau = 0.8;
  auto f = [&](double t) { return 2.0 * (1 - std::exp(-t / tau)); };
  const Record r = Sample(f, 20 * tau);
  const StepMetrics m = ComputeStepMetrics(r.t, r.y, 2.1, 0, 0);
  ASSERT_TRUE(m.valid) << m.problem;
  EXPECT_TRUE(m.rose);
  EXPECT_NEAR(m.rise_time, tau * std::log(9.0), kTimeTol);
  EXPECT_NEAR(m.settling_time, tau * std::log(20.0), kTimeTol);
  EXPECT_NEAR(m.overshoot, 0, kOvershootTol);  // the tail mean is a hair below the last samples
  EXPECT_NEAR(m.final_value, 2.0, 1e-6);
  EXPECT_NEAR(m.static_error, 0.1, 1e-6);
  EXPECT_NEAR(m.relative_static_error, 0.1 / 2.1, 1e-6);
  EXPECT_TRUE(m.settled);
}

TEST(TuneMetrics, SecondOrderUnderdamped) {
  for (double zeta : {0.2, 0.5, 0.7}) {
    const double wn = 3.0;
    const double wd = wn * std::sqrt(1 - zeta * zeta);
    const double phi = std::acos(zeta);
    auto f = [&](double t) {
      return 1 - std::exp(-zeta * wn * t) / std::sqrt(1 - zeta * zeta) * std::sin(wd * t + phi);
    };
    const Record r = Sample(f, 40 / (zeta * wn));
    const StepMetrics m = ComputeStepMetrics(r.t, r.y, 1, 0, 0);
    ASSERT_TRUE(m.valid) << m.problem;
    // closed forms
    EXPECT_NEAR(m.overshoot, std::exp(-M_PI * zeta / std::sqrt(1 - zeta * zeta)), kOvershootTol);
    EXPECT_NEAR(m.peak_time, M_PI / wd, 1.5 * kDt);
    // rise: first crossings of 0.1 and 0.9 (monotonic up to the peak)
    const double tp = M_PI / wd;
    EXPECT_NEAR(m.rise_time, Root(f, 0, tp, 0.9) - Root(f, 0, tp, 0.1), kTimeTol);
    // settling: the last time |y - 1| = 0.05, found by scanning the envelope's extrema
    double last = 0;
    for (int k = 0;; ++k) {
      const double tk = k * M_PI / wd;  // extrema of the response
      if (std::exp(-zeta * wn * tk) / std::sqrt(1 - zeta * zeta) < 0.05 && k > 0) break;
      if (std::abs(f(tk) - 1) > 0.05) {
        const double level = f(tk) > 1 ? 1.05 : 0.95;
        last = Root(f, tk, tk + M_PI / wd, level);
      }
    }
    EXPECT_NEAR(m.settling_time, last, kTimeTol) << "zeta " << zeta;
    EXPECT_NEAR(m.static_error, 0, 1e-6);
  }
}

TEST(TuneMetrics, NonMinimumPhaseIgnoresTheInitialDip) {
  // (1 - 2s) / (s + 1)^2: y = 1 - e^-t - 3 t e^-t dips to -0.3 before rising
  auto f = [](double t) { return 1 - std::exp(-t) - 3 * t * std::exp(-t); };
  const Record r = Sample(f, 40);
  const StepMetrics m = ComputeStepMetrics(r.t, r.y, 1, 0, 0);
  ASSERT_TRUE(m.valid) << m.problem;
  // the minimum is at t = 2/3; the rise starts at the upward 10 % crossing after it
  const double t10 = Root(f, 2.0 / 3, 10, 0.1);
  const double t90 = Root(f, 2.0 / 3, 10, 0.9);
  EXPECT_NEAR(m.t10, t10, kTimeTol);
  EXPECT_NEAR(m.rise_time, t90 - t10, kTimeTol);
  EXPECT_NEAR(m.settling_time, Root(f, 2.0 / 3, 20, 0.95), kTimeTol);
  EXPECT_EQ(m.overshoot, 0);
}

TEST(TuneMetrics, StepDownAndOffsetAreSymmetric) {
  const double zeta = 0.4, wn = 2.0;
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  auto up = [&](double t) {
    return 1 - std::exp(-zeta * wn * t) / std::sqrt(1 - zeta * zeta) *
                   std::sin(wd * t + std::acos(zeta));
  };
  const Record a = Sample(up, 30);
  const Record b = Sample([&](double t) { return 3.0 - 0.5 * up(t); }, 30);
  const StepMetrics ma = ComputeStepMetrics(a.t, a.y, 1, 0, 0);
  const StepMetrics mb = ComputeStepMetrics(b.t, b.y, 2.5, 0, 3.0);
  ASSERT_TRUE(ma.valid && mb.valid);
  EXPECT_NEAR(ma.rise_time, mb.rise_time, kTimeTol);
  EXPECT_NEAR(ma.settling_time, mb.settling_time, kTimeTol);
  EXPECT_NEAR(ma.overshoot, mb.overshoot, 1e-9);
  EXPECT_NEAR(mb.amplitude, -0.5, 1e-6);
}

TEST(TuneMetrics, RobustToNoise) {
  const double zeta = 0.5, wn = 4.0;
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  auto f = [&](double t) {
    return 1 - std::exp(-zeta * wn * t) / std::sqrt(1 - zeta * zeta) *
                   std::sin(wd * t + std::acos(zeta));
  };
  // a delay before the step, with noise on the flat part too
  Record clean, noisy;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> noise(-0.005, 0.005);
  for (int k = 0; k * kDt <= 12; ++k) {
    const double t = k * kDt;
    const double y = t < 1 ? 0 : f(t - 1);
    clean.t.push_back(t);
    clean.y.push_back(y);
    noisy.t.push_back(t);
    noisy.y.push_back(y + noise(rng));
  }
  const StepMetrics mc = ComputeStepMetrics(clean.t, clean.y, 1, 1, 0);
  StepMetricsOptions o;
  o.smoothing = 21;
  const StepMetrics mn = ComputeStepMetrics(noisy.t, noisy.y, 1, 1, 0, o);
  const StepMetrics raw = ComputeStepMetrics(noisy.t, noisy.y, 1, 1, 0);
  ASSERT_TRUE(mc.valid && mn.valid && raw.valid);
  EXPECT_NEAR(mn.rise_time, mc.rise_time, kNoisyTimeTol);
  EXPECT_NEAR(mn.settling_time, mc.settling_time, kNoisyTimeTol);
  EXPECT_NEAR(mn.overshoot, mc.overshoot, kNoisyOvershootTol);
  // even unfiltered, the rise starts at the real rise, not at a noise spike before the step
  EXPECT_NEAR(raw.rise_time, mc.rise_time, kNoisyTimeTol);
  EXPECT_NEAR(raw.t10, mc.t10, kNoisyTimeTol);
  EXPECT_TRUE(raw.settled);
}

TEST(TuneMetrics, UnsettledAndFlatRecords) {
  // a sustained oscillation never settles
  const Record osc = Sample([](double t) { return 1 - std::cos(3 * t); }, 20);
  const StepMetrics m = ComputeStepMetrics(osc.t, osc.y, 1, 0, 0);
  ASSERT_TRUE(m.valid);
  EXPECT_FALSE(m.settled);
  // a flat record has no step
  const Record flat = Sample([](double) { return 0.3; }, 2);
  const StepMetrics f = ComputeStepMetrics(flat.t, flat.y, 1, 0, std::nan(""));
  EXPECT_FALSE(f.valid);
  EXPECT_FALSE(f.problem.empty());
  // a record that never reaches 90 %
  const Record slow = Sample([](double t) { return t; }, 1);
  const StepMetrics s = ComputeStepMetrics(slow.t, slow.y, 10, 0, 0, {});
  ASSERT_TRUE(s.valid);
  EXPECT_FALSE(s.settled);  // still ramping through its final window
}

TEST(TuneMetrics, RejectsBadInput) {
  const std::vector<double> t = {0, 1, 2, 3}, y = {0, 1, 1, 1};
  EXPECT_THROW((void)ComputeStepMetrics(t, {0, 1}, 1, 0, 0), std::invalid_argument);
  EXPECT_THROW((void)ComputeStepMetrics({0, 1}, {0, 1}, 1, 0, 0), std::invalid_argument);
  EXPECT_THROW((void)ComputeStepMetrics({0, 2, 1, 3}, y, 1, 0, 0), std::invalid_argument);
  EXPECT_THROW((void)ComputeStepMetrics(t, {0, NAN, 1, 1}, 1, 0, 0), std::invalid_argument);
  StepMetricsOptions bad;
  bad.band = 0;
  EXPECT_THROW((void)ComputeStepMetrics(t, y, 1, 0, 0, bad), std::invalid_argument);
}

TEST(TuneMetrics, MovingMedianRemovesSpikes) {
  std::vector<double> v(50, 1.0);
  v[20] = 100;
  const std::vector<double> m = MovingMedian(v, 5);
  for (double x : m) EXPECT_EQ(x, 1.0);
}

}  // namespace
}  // namespace armenv::tune
