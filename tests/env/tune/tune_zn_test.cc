// Ziegler–Nichols on plants with analytic answers: the reaction curve of a first-order-plus-delay
// process (L = θ, T = τ, K exactly) and of an overdamped second-order one (tangent at the
// analytic inflection point), an integrating process, and the ultimate-gain search on 1/(s+1)^3
// (Ku = 8, Tu = 2π/√3), simulated numerically by LinearPlant.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "env/tune/linear_plant.h"
#include "env/tune/reaction_curve.h"
#include "env/tune/refine.h"
#include "env/tune/ultimate.h"
#include "env/tune/zn_rules.h"

namespace armenv::tune {
namespace {

// the tangent is taken from sampled central differences: a few samples of error
constexpr double kCurveRelTol = 5e-3;
// the ultimate search: bisection to 1e-3, then the zero of the fitted growth rate interpolated
// between the bracket's ends (measured: 1e-11 off on this plant)
constexpr double kUltimateRelTol = 1e-6;

Response Analytic(double (*f)(double), double dt, double duration) {
  Response r;
  for (int k = 0; k * dt <= duration + 1e-12; ++k) {
    r.time.push_back(k * dt);
    r.output.push_back(f(k * dt));
    r.command.push_back(0);
    r.control.push_back(1);
  }
  return r;
}

double Fopdt(double t) {  // K = 1.25, τ = 4, θ = 0.9, unit input step
  return t < 0.9 ? 0 : 1.25 * (1 - std::exp(-(t - 0.9) / 4));
}

TEST(TuneZieglerNichols, ReactionCurveOfDelayedFirstOrder) {
  const ReactionCurve c = FitReactionCurve(Analytic(Fopdt, 1e-3, 60), 1.0);
  EXPECT_EQ(c.kind, ProcessKind::kSelfRegulating);
  EXPECT_NEAR(c.delay, 0.9, kCurveRelTol * 0.9);
  EXPECT_NEAR(c.time_constant, 4, kCurveRelTol * 4);
  EXPECT_NEAR(c.gain, 1.25, kCurveRelTol * 1.25);
  // and Table 3 from the identified curve: the hand values
  const StandardPid pid = ReactionCurveGains(c, ControllerType::kPID);
  EXPECT_NEAR(pid.kp, 4.267, 2 * kCurveRelTol * 4.267);
  EXPECT_NEAR(pid.ti, 1.8, 2 * kCurveRelTol * 1.8);
  EXPECT_NEAR(pid.td, 0.45, 2 * kCurveRelTol * 0.45);
}

TEST(TuneZieglerNichols, ReactionCurveOfOverdampedSecondOrderFromSimulation) {
  // 2 / ((3s + 1)(s + 1)), input step 0.5: inflection at t_i = ln(τ1/τ2) τ1 τ2 / (τ1 - τ2)
  const double t1 = 3, t2 = 1, k = 2, du = 0.5;
  LinearPlant plant({k}, {t1 * t2, t1 + t2, 1}, 1e-3, 2);
  const ReactionCurve c = FitReactionCurve(plant.OpenLoopStep(du, 40), du);
  const double ti = std::log(t1 / t2) * t1 * t2 / (t1 - t2);
  auto y = [&](double t) {
    return k * du * (1 - (t1 * std::exp(-t / t1) - t2 * std::exp(-t / t2)) / (t1 - t2));
  };
  const double slope = k * du * (std::exp(-ti / t1) - std::exp(-ti / t2)) / (t1 - t2);
  EXPECT_EQ(c.kind, ProcessKind::kSelfRegulating);
  EXPECT_NEAR(c.inflection_time, ti, 0.01);
  EXPECT_NEAR(c.slope, slope, kCurveRelTol * slope);
  EXPECT_NEAR(c.delay, ti - y(ti) / slope, kCurveRelTol);
  EXPECT_NEAR(c.time_constant, k * du / slope, kCurveRelTol * k * du / slope);
  EXPECT_NEAR(c.gain, k, kCurveRelTol * k);
}

TEST(TuneZieglerNichols, ReactionCurveOfIntegratingProcess) {
  // a damped joint: 1 / (s (J s + b)), J = 2, b = 4: slope -> du / b, asymptote delay J / b
  const double j = 2, b = 4, du = 3;
  LinearPlant plant({1}, {j, b, 0}, 1e-3, 2);
  const ReactionCurve c = FitReactionCurve(plant.OpenLoopStep(du, 8), du);
  EXPECT_EQ(c.kind, ProcessKind::kIntegrating);
  EXPECT_NEAR(c.normalized_slope, 1 / b, kCurveRelTol / b);
  EXPECT_NEAR(c.delay, j / b, kCurveRelTol * j / b);
  // Kp = 1.2 / (R L) = 1.2 b^2 / J, and the resulting loop is stable
  const StandardPid pid = ReactionCurveGains(c, ControllerType::kPID);
  EXPECT_NEAR(pid.kp, 1.2 * b * b / j, 2 * kCurveRelTol * 1.2 * b * b / j);
  const ParallelPid g = ToParallel(pid);
  const Response r = plant.ClosedLoopStep({g.p, g.i, g.d, 1e9, true}, 1, 30);
  const StepMetrics m = ClosedLoopMetrics(r);
  ASSERT_TRUE(m.valid);
  EXPECT_TRUE(m.settled);
}

TEST(TuneZieglerNichols, ReactionCurveRejectsPlantsWithoutInflection) {
  // undamped double integrator: the slope grows for ever
  LinearPlant dbl({1}, {1, 0, 0}, 1e-3, 1);
  EXPECT_THROW((void)FitReactionCurve(dbl.OpenLoopStep(1, 5), 1), TuneError);
  // first order without delay: the tangent at t = 0 gives L = 0
  LinearPlant first({1}, {1, 1}, 1e-3, 1);
  EXPECT_THROW((void)FitReactionCurve(first.OpenLoopStep(1, 20), 1), TuneError);
  // a lightly damped oscillator that has not settled in the record
  LinearPlant ringing({1}, {1, 0.02, 1}, 1e-3, 1);
  EXPECT_THROW((void)FitReactionCurve(ringing.OpenLoopStep(1, 20), 1), TuneError);
}

TEST(TuneZieglerNichols, OscillationAnalysisOfDampedSine) {
  std::vector<double> t, y;
  const double sigma = 0.3, w = 5;
  for (int k = 0; k <= 20000; ++k) {
    t.push_back(k * 1e-3);
    y.push_back(2 + std::exp(-sigma * t.back()) * std::sin(w * t.back()));
  }
  const Oscillation o = AnalyzeOscillation(t, y, 0);
  ASSERT_TRUE(o.oscillating);
  EXPECT_NEAR(o.period, 2 * M_PI / w, 1e-3);
  EXPECT_NEAR(o.growth_per_period, -sigma * 2 * M_PI / w, 1e-3);
}

TEST(TuneZieglerNichols, UltimateGainOfTripleLag) {
  // 1 / (s + 1)^3: -180° at ω = √3, |G| = 1/8 there
  LinearPlant plant({1}, {1, 3, 3, 1}, 0.01, 10);
  UltimateOptions o;
  o.amplitude = 1;
  o.kp_start = 0.5;
  o.duration = 40;
  const UltimateResult u = FindUltimateGain(plant, o);
  EXPECT_NEAR(u.ku, 8, kUltimateRelTol * 8);
  EXPECT_NEAR(u.tu, 2 * M_PI / std::sqrt(3.0), kUltimateRelTol * 2 * M_PI / std::sqrt(3.0));
  EXPECT_LT(std::abs(u.growth_per_period_at_ku), o.sustained_tolerance);
  // the trials bracket Ku: lower gains decay, higher ones grow
  for (const UltimateTrial& t : u.trials) {
    if (t.kp < 0.99 * 8) {
      EXPECT_LT(t.growth_per_period, 0) << t.kp;
    }
    if (t.kp > 1.01 * 8) {
      EXPECT_GT(t.growth_per_period, 0) << t.kp;
    }
  }
  // Table 4's PID on the same plant is stable (decays) though not well damped
  const ParallelPid g = ToParallel(ZieglerNicholsUltimate(ControllerType::kPID, u.ku, u.tu));
  const Response r = plant.ClosedLoopStep({g.p, g.i, g.d, 1e9, true}, 1, 60);
  const Oscillation tail = AnalyzeOscillation(r.time, r.output, 0);
  EXPECT_LT(tail.growth_per_period, 0);
  EXPECT_TRUE(ClosedLoopMetrics(r).settled);
}

TEST(TuneZieglerNichols, UltimateSearchReportsPlantsWithoutUltimateGain) {
  // first order: P-only never oscillates
  LinearPlant first({1}, {1, 1}, 0.01, 4);
  UltimateOptions o;
  o.kp_start = 1;
  o.kp_max = 1e3;
  o.duration = 10;
  o.max_duration = 10;
  EXPECT_THROW((void)FindUltimateGain(first, o), TuneError);
  // undamped oscillator: every gain oscillates without decaying
  LinearPlant undamped({1}, {1, 0, 1}, 0.01, 4);
  o.max_duration = 80;
  EXPECT_THROW((void)FindUltimateGain(undamped, o), TuneError);
  // records too short for the period are reported, not misread as decaying
  o.max_duration = o.duration = 6;
  EXPECT_THROW((void)FindUltimateGain(undamped, o), TuneError);
}

}  // namespace
}  // namespace armenv::tune
