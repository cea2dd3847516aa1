// The Ziegler–Nichols rule tables (paper's Tables 3 and 4) against hand-computed values.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "env/tune/zn_rules.h"

namespace armenv::tune {
namespace {

// the rules are closed-form arithmetic: only rounding separates them from the hand values
constexpr double kExact = 1e-12;
// the issue states Kp ≈ 4.267 (three decimals)
constexpr double kThreeDecimals = 5e-4;

TEST(TuneRules, SCurveHandValues) {
  // K = 1.25, τ = 4, θ = 0.9: Table 3 with the process gain, Kp = 1.2 T / (K L)
  const StandardPid pid = ZieglerNicholsStep(ControllerType::kPID, 1.25, 4, 0.9);
  EXPECT_NEAR(pid.kp, 4.267, kThreeDecimals);
  EXPECT_NEAR(pid.kp, 1.2 * 4 / (1.25 * 0.9), kExact);
  EXPECT_NEAR(pid.ti, 1.8, kExact);
  EXPECT_NEAR(pid.td, 0.45, kExact);

  const StandardPid p = ZieglerNicholsStep(ControllerType::kP, 1.25, 4, 0.9);
  EXPECT_NEAR(p.kp, 4 / (1.25 * 0.9), kExact);
  EXPECT_TRUE(std::isinf(p.ti));
  EXPECT_EQ(p.td, 0);

  const StandardPid pi = ZieglerNicholsStep(ControllerType::kPI, 1.25, 4, 0.9);
  EXPECT_NEAR(pi.kp, 0.9 * 4 / (1.25 * 0.9), kExact);
  EXPECT_NEAR(pi.ti, 0.9 / 0.3, kExact);
  EXPECT_EQ(pi.td, 0);
}

TEST(TuneRules, SCurveUnitGainIsThePapersTable) {
  // with K = 1 the rules are the paper's Table 3 exactly: T/L, 0.9 T/L, 1.2 T/L
  for (double t : {0.5, 2.0, 7.0}) {
    for (double l : {0.1, 0.9, 3.0}) {
      EXPECT_NEAR(ZieglerNicholsStep(ControllerType::kP, 1, t, l).kp, t / l, kExact);
      EXPECT_NEAR(ZieglerNicholsStep(ControllerType::kPI, 1, t, l).kp, 0.9 * t / l, kExact);
      EXPECT_NEAR(ZieglerNicholsStep(ControllerType::kPID, 1, t, l).kp, 1.2 * t / l, kExact);
    }
  }
}

TEST(TuneRules, SlopeFormAgreesWithGainForm) {
  // R = K / T: the reaction-rate form gives the same gains
  for (auto type : {ControllerType::kP, ControllerType::kPI, ControllerType::kPID}) {
    const StandardPid a = ZieglerNicholsStep(type, 1.25, 4, 0.9);
    const StandardPid b = ZieglerNicholsSlope(type, 1.25 / 4, 0.9);
    EXPECT_NEAR(a.kp, b.kp, kExact);
    EXPECT_EQ(a.ti, b.ti);
    EXPECT_EQ(a.td, b.td);
  }
}

TEST(TuneRules, UltimateHandValues) {
  // closed loop: Kp = 0.6 Ku, Ti = Tu / 2, Td = Tu / 8 (and the P and PI rows)
  for (double ku : {1.0, 8.0, 2.5e4}) {
    for (double tu : {0.01, 3.6275987, 12.0}) {
      const StandardPid pid = ZieglerNicholsUltimate(ControllerType::kPID, ku, tu);
      EXPECT_NEAR(pid.kp, 0.6 * ku, kExact * ku);
      EXPECT_NEAR(pid.ti, tu / 2, kExact * tu);
      EXPECT_NEAR(pid.td, tu / 8, kExact * tu);
      const StandardPid pi = ZieglerNicholsUltimate(ControllerType::kPI, ku, tu);
      EXPECT_NEAR(pi.kp, 0.45 * ku, kExact * ku);
      EXPECT_NEAR(pi.ti, tu / 1.2, kExact * tu);
      EXPECT_EQ(pi.td, 0);
      const StandardPid p = ZieglerNicholsUltimate(ControllerType::kP, ku, tu);
      EXPECT_NEAR(p.kp, 0.5 * ku, kExact * ku);
      EXPECT_TRUE(std::isinf(p.ti));
    }
  }
}

TEST(TuneRules, ParallelForm) {
  // Ku = 8, Tu = 2: Kp = 4.8, Ti = 1, Td = 0.25 => p = 4.8, i = 4.8, d = 1.2
  const ParallelPid g = ToParallel(ZieglerNicholsUltimate(ControllerType::kPID, 8, 2));
  EXPECT_NEAR(g.p, 4.8, kExact);
  EXPECT_NEAR(g.i, 4.8, kExact);
  EXPECT_NEAR(g.d, 1.2, kExact);
  const ParallelPid p = ToParallel(ZieglerNicholsUltimate(ControllerType::kP, 8, 2));
  EXPECT_EQ(p.i, 0);
  EXPECT_EQ(p.d, 0);
}

TEST(TuneRules, RejectsBadInputs) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)ZieglerNicholsStep(ControllerType::kPID, 0, 4, 0.9), std::invalid_argument);
  EXPECT_THROW((void)ZieglerNicholsStep(ControllerType::kPID, 1, -4, 0.9), std::invalid_argument);
  EXPECT_THROW((void)ZieglerNicholsStep(ControllerType::kPID, 1, 4, 0), std::invalid_argument);
  EXPECT_THROW((void)ZieglerNicholsSlope(ControllerType::kPID, nan, 1), std::invalid_argument);
  EXPECT_THROW((void)ZieglerNicholsUltimate(ControllerType::kPID, -1, 1), std::invalid_argument);
  EXPECT_THROW((void)ZieglerNicholsUltimate(ControllerType::kPID, 1, 0), std::invalid_argument);
  EXPECT_EQ(ParseControllerType("pid"), ControllerType::kPID);
  EXPECT_EQ(ParseControllerType("PI"), ControllerType::kPI);
  EXPECT_EQ(ParseControllerType("P"), ControllerType::kP);
  EXPECT_EQ(ParseControllerType("pd"), ControllerType::kPD);
  EXPECT_THROW((void)ParseControllerType("PDI"), std::invalid_argument);
  // Tables 3 and 4 have no PD row
  EXPECT_THROW((void)ZieglerNicholsStep(ControllerType::kPD, 1.25, 4, 0.9), std::invalid_argument);
  EXPECT_THROW((void)ZieglerNicholsSlope(ControllerType::kPD, 1, 1), std::invalid_argument);
  EXPECT_THROW((void)ZieglerNicholsUltimate(ControllerType::kPD, 8, 2), std::invalid_argument);
}

}  // namespace
}  // namespace armenv::tune
