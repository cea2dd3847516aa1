// The empirical procedure as an automatic refinement, on linear joint-like plants: the result
// meets its stated targets when re-measured independently.
#include <gtest/gtest.h>

#include <cmath>

#include "env/tune/linear_plant.h"
#include "env/tune/reaction_curve.h"
#include "env/tune/refine.h"
#include "env/tune/zn_rules.h"

namespace armenv::tune {
namespace {

void ExpectMeets(const StepMetrics& m, const RefineTargets& t) {
  ASSERT_TRUE(m.valid) << m.problem;
  EXPECT_TRUE(m.rose);
  EXPECT_LE(m.rise_time, t.rise_time);
  EXPECT_LE(m.overshoot, t.overshoot);
  EXPECT_TRUE(m.settled);
  EXPECT_LE(m.settling_time, t.settling_time);
  EXPECT_LE(std::abs(m.relative_static_error), t.static_error);
}

TEST(TuneRefine, DampedJointFromWeakGains) {
  // J = 2, b = 0.5: a joint without gravity; start far too soft
  LinearPlant plant({1}, {2, 0.5, 0}, 2e-3, 1);
  RefineTargets targets;
  RefineOptions options;
  options.amplitude = 0.5;
  options.duration = 4;
  options.i_clamp = 100;
  const RefineResult r = RefineGains(plant, {1, 0, 0, 0, true}, targets, options);
  EXPECT_TRUE(r.met);
  ASSERT_FALSE(r.rounds.empty());
  EXPECT_EQ(r.rounds.back().action, "done");
  // independently re-measured
  ExpectMeets(ClosedLoopMetrics(plant.ClosedLoopStep(r.gains, 0.5, 4)), targets);
  EXPECT_GT(r.gains.p, 1);
  EXPECT_GT(r.gains.d, 0);
}

TEST(TuneRefine, SpringNeedsIntegralForStaticError) {
  // a joint with a spring (gravity-like stiffness): P/PD leaves a static error k / (k + Kp)
  LinearPlant plant({1}, {1, 2, 20}, 2e-3, 1);
  RefineTargets targets;
  targets.static_error = 0.005;
  RefineOptions options;
  options.amplitude = 0.2;
  options.i_clamp = 50;
  const RefineResult r = RefineGains(plant, {5, 0, 0, 0, true}, targets, options);
  EXPECT_TRUE(r.met);
  EXPECT_GT(r.gains.i, 0);
  EXPECT_EQ(r.gains.i_clamp, 50);
  ExpectMeets(ClosedLoopMetrics(plant.ClosedLoopStep(r.gains, 0.2, options.duration)), targets);
}

// (gains, gains) => equal up to rounding (x * f / f need not give x back exactly)
bool SameGains(const LoopGains& a, const LoopGains& b) {
  auto same = [](double x, double y) {
    return std::abs(x - y) <= 1e-9 * std::max(std::abs(x), 1.0);
  };
  return same(a.p, b.p) && same(a.i, b.i) && same(a.d, b.d);
}

TEST(TuneRefine, TypeLimitsTheGainsThatMove) {
  // the spring joint from PID-like starting gains: each type keeps its excluded gains at zero in
  // every round, and moves the ones it has
  LinearPlant plant({1}, {1, 2, 20}, 2e-3, 1);
  RefineTargets targets;
  targets.static_error = 0.005;
  const LoopGains start{5, 2, 0.5, 0, true};
  for (ControllerType type :
       {ControllerType::kP, ControllerType::kPI, ControllerType::kPD, ControllerType::kPID}) {
    RefineOptions options;
    options.amplitude = 0.2;
    options.i_clamp = 50;
    options.type = type;
    const RefineResult r = RefineGains(plant, start, targets, options);
    const char* name = ControllerTypeName(type);
    ASSERT_FALSE(r.rounds.empty()) << name;
    for (const RefineRound& round : r.rounds) {
      if (!HasIntegral(type)) {
        EXPECT_EQ(round.gains.i, 0) << name;
      }
      if (!HasDerivative(type)) {
        EXPECT_EQ(round.gains.d, 0) << name;
      }
    }
    if (!HasIntegral(type)) {
      EXPECT_EQ(r.gains.i, 0) << name;
    }
    if (!HasDerivative(type)) {
      EXPECT_EQ(r.gains.d, 0) << name;
    }
    // what a type may move, it tries: P its Kp (the only gain it has; lowering it against the
    // overshoot), PD its Kd against the overshoot, PI its Ki against the spring's static error
    // k / (k + Kp)
    bool p_moved = false, i_moved = false, d_moved = false;
    for (const RefineRound& round : r.rounds) {
      p_moved = p_moved || round.gains.p != start.p;
      i_moved = i_moved || round.gains.i > start.i;
      d_moved = d_moved || round.gains.d > start.d;
    }
    switch (type) {
      case ControllerType::kP:
        EXPECT_TRUE(p_moved);
        break;
      case ControllerType::kPD:
        EXPECT_TRUE(d_moved);
        EXPECT_GT(r.gains.d, start.d);
        break;
      case ControllerType::kPI:
        EXPECT_TRUE(i_moved);
        EXPECT_GT(r.gains.i, start.i);
        break;
      case ControllerType::kPID:
        EXPECT_TRUE(r.met);
        break;
    }
    // it never returns to gains it has left (raise Kp, lower Kp, raise Kp, ... would cycle to
    // the round limit): it stops before the limit
    std::vector<LoopGains> left;
    for (size_t k = 1; k < r.rounds.size(); ++k) {
      const LoopGains& before = r.rounds[k - 1].gains;
      const LoopGains& now = r.rounds[k].gains;
      if (SameGains(before, now)) continue;
      left.push_back(before);
      for (const LoopGains& g : left) {
        EXPECT_FALSE(SameGains(g, now)) << name << ": round " << k << " returns to p " << now.p
                                        << " i " << now.i << " d " << now.d;
      }
    }
    EXPECT_LT(static_cast<int>(r.rounds.size()), options.max_rounds) << name;
    // without an integral the static error stays
    if (!HasIntegral(type)) {
      EXPECT_FALSE(r.met) << name;
      EXPECT_GT(std::abs(r.metrics.relative_static_error), targets.static_error) << name;
    }
  }
}

TEST(TuneRefine, RejectsBadOptions) {
  LinearPlant plant({1}, {1, 1, 0}, 1e-2, 1);
  RefineOptions o;
  o.factor = 1;
  EXPECT_THROW((void)RefineGains(plant, {1, 0, 0, 0, true}, {}, o), TuneError);
  EXPECT_THROW((void)RefineGains(plant, {0, 0, 0, 0, true}, {}, {}), TuneError);
}

}  // namespace
}  // namespace armenv::tune
