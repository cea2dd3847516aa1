// The PID against hand computations of control_toolbox's rules, and the angle helpers.
#include "env/sim/pid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace armenv::sim {
namespace {

// tolerance for results that are a few floating-point operations away from the hand value
constexpr double kTight = 1e-12;

PidGains Gains(double p, double i, double d, double imin, double imax, bool antiwindup) {
  PidGains g;
  g.p = p;
  g.i = i;
  g.d = d;
  g.i_clamp_min = imin;
  g.i_clamp_max = imax;
  g.antiwindup = antiwindup;
  g.has_i_clamp = true;
  return g;
}

TEST(SimPid, OneUpdateMatchesHandComputation) {
  const PidGains g = Gains(10, 4, 0.5, -1, 1, false);
  PidState s;
  s.p_error_last = 0.1;
  s.i_error = 0.05;
  const double error = 0.3, dt = 0.01;
  // p*e + clamp(i * (i_error + dt*e), imin, imax) + d*(e - e_last)/dt
  const double i_error = 0.05 + dt * error;
  const double expected = 10 * error + 4 * i_error + 0.5 * (error - 0.1) / dt;
  EXPECT_NEAR(PidUpdate(g, error, dt, &s), expected, kTight);
  EXPECT_NEAR(s.i_error, i_error, kTight);
  EXPECT_EQ(s.p_error_last, error);
  EXPECT_EQ(s.p_error, error);
}

TEST(SimPid, IntegralTermClampedWithoutAntiwindupButErrorKeepsGrowing) {
  // the paper's case: i != 0 with the default clamp 0
  const PidGains g = Gains(2, 100, 0, 0, 0, false);
  PidState s;
  double u = 0;
  for (int k = 0; k < 100; ++k) u = PidUpdate(g, 1.0, 0.01, &s);
  EXPECT_NEAR(s.i_error, 1.0, kTight);  // accumulates as control_toolbox does
  // but the integral term is clamped to 0: the output is the P term and the D term
  EXPECT_NEAR(u, 2.0, kTight);
}

TEST(SimPid, AntiwindupClampsTheIntegratedError) {
  const PidGains g = Gains(0, 2, 0, -0.5, 0.5, true);
  PidState s;
  double u = 0;
  for (int k = 0; k < 100; ++k) u = PidUpdate(g, 1.0, 0.1, &s);
  // i_error clamped to i_max / |i| = 0.25, so the term is 0.5
  EXPECT_NEAR(s.i_error, 0.25, kTight);
  EXPECT_NEAR(u, 0.5, kTight);
  // and it starts to unwind at once when the error changes sign
  u = PidUpdate(g, -1.0, 0.1, &s);
  EXPECT_NEAR(s.i_error, 0.15, kTight);
  EXPECT_NEAR(u, 0.3, kTight);
}

TEST(SimPid, WithoutAntiwindupTheErrorMustUnwindFirst) {
  const PidGains g = Gains(0, 2, 0, -0.5, 0.5, false);
  PidState s;
  for (int k = 0; k < 100; ++k) (void)PidUpdate(g, 1.0, 0.1, &s);
  EXPECT_NEAR(s.i_error, 10.0, 1e-9);
  // 2 * (10 - 0.1) is still clamped to 0.5
  EXPECT_NEAR(PidUpdate(g, -1.0, 0.1, &s), 0.5, kTight);
}

TEST(SimPid, VelocityErrorReplacesTheDifference) {
  const PidGains g = Gains(3, 0, 2, 0, 0, false);
  PidState s;
  EXPECT_NEAR(PidUpdateWithDerivative(g, 0.5, -0.25, 0.001, &s), 3 * 0.5 + 2 * -0.25, kTight);
  EXPECT_EQ(s.d_error, -0.25);
}

TEST(SimPid, ZeroDtAndBadErrorsDoNothing) {
  const PidGains g = Gains(1, 1, 1, -1, 1, false);
  PidState s;
  s.i_error = 0.5;
  s.p_error_last = 0.2;
  EXPECT_EQ(PidUpdate(g, 1.0, 0.0, &s), 0.0);
  EXPECT_EQ(PidUpdate(g, NAN, 0.01, &s), 0.0);
  EXPECT_EQ(PidUpdate(g, INFINITY, 0.01, &s), 0.0);
  EXPECT_EQ(s.i_error, 0.5);
  EXPECT_EQ(s.p_error_last, 0.2);
  EXPECT_THROW((void)PidUpdate(g, 1.0, -0.01, &s), std::invalid_argument);
  EXPECT_THROW(CheckPidGains(Gains(NAN, 0, 0, 0, 0, false), "x"), std::invalid_argument);
  EXPECT_THROW(CheckPidGains(Gains(1, 0, 0, 1, 2, false), "x"), std::invalid_argument);
  EXPECT_NO_THROW(CheckPidGains(Gains(1, 0, 0, -1, 2, false), "x"));
}

TEST(SimPid, AngleHelpers) {
  EXPECT_NEAR(NormalizeAngle(3 * M_PI / 2), -M_PI / 2, kTight);
  EXPECT_NEAR(NormalizeAngle(-3 * M_PI / 2), M_PI / 2, kTight);
  EXPECT_NEAR(ShortestAngularDistance(3.0, -3.0), 2 * M_PI - 6.0, kTight);
  double d = 0;
  // inside wide limits: the short way
  EXPECT_TRUE(ShortestAngularDistanceWithLargeLimits(3.0, -3.0, -10, 10, &d));
  EXPECT_NEAR(d, 2 * M_PI - 6.0, kTight);
  // the short way crosses the limit at +pi: go the long way round
  EXPECT_TRUE(ShortestAngularDistanceWithLargeLimits(3.0, -3.0, -3.1, 3.1, &d));
  EXPECT_NEAR(d, -6.0, kTight);
  EXPECT_TRUE(ShortestAngularDistanceWithLargeLimits(-2.5, 2.5, -3, 3, &d));
  EXPECT_NEAR(d, 5.0, kTight);
  // from outside the limits: a direction is still given, but the call reports failure
  EXPECT_FALSE(ShortestAngularDistanceWithLargeLimits(2.0, 0.5, -1, 1, &d));
  EXPECT_NEAR(d, -1.5, kTight);
}

}  // namespace
}  // namespace armenv::sim

namespace armenv::sim {
namespace {

TEST(SimPid, NormalizeAngleFastPathIsBitIdenticalToFmod) {
  // the reference: angles::normalize_angle written with two fmods
  auto reference = [](double a) {
    const double two_pi = 2.0 * M_PI;
    double p = std::fmod(std::fmod(a, two_pi) + two_pi, two_pi);
    if (p > M_PI) p -= two_pi;
    return p;
  };
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-7, 7);
  for (int k = 0; k < 200000; ++k) {
    const double a = u(rng);
    EXPECT_EQ(NormalizeAngle(a), reference(a)) << a;
  }
  for (double a : {0.0, -0.0, M_PI, -M_PI, 2 * M_PI, -2 * M_PI, std::nextafter(2 * M_PI, 0.0),
                   std::nextafter(-2 * M_PI, 0.0), 1e-300, -1e-300, 100.0, -100.0}) {
    EXPECT_EQ(NormalizeAngle(a), reference(a)) << a;
  }
}

}  // namespace
}  // namespace armenv::sim
