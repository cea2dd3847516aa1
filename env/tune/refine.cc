#include "env/tune/refine.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "env/tune/reaction_curve.h"

namespace armenv::tune {
namespace {

// cost of a record that never reached 90 % / never settled (dominates any finite violation)
constexpr double kUnrisenCost = 100;
constexpr double kUnsettledCost = 10;
// an action must improve its characteristic by at least this fraction to be kept
constexpr double kMinImprovement = 0.01;

enum Gain { kKp = 0, kKi = 1, kKd = 2, kLowerKp = 3, kNone = 4 };

// (gains, gains) => equal up to rounding (p * f / f need not give p back bit for bit)
bool SameGains(const LoopGains& a, const LoopGains& b) {
  auto same = [](double x, double y) {
    return std::abs(x - y) <= 1e-9 * std::max({std::abs(x), std::abs(y), 1e-300});
  };
  return same(a.p, b.p) && same(a.i, b.i) && same(a.d, b.d);
}

const char* ActionName(Gain g) {
  switch (g) {
    case kKp:
      return "raise Kp (rise time)";
    case kKi:
      return "raise Ki (static error)";
    case kKd:
      return "raise Kd (overshoot)";
    case kLowerKp:
      return "lower Kp (overshoot, Kd at its limit)";
    case kNone:
      return "done";
  }
  return "?";
}

// (record) => number of sign changes of the error after the response first reached 90 %
int Crossings(const Response& r, const StepMetrics& m) {
  int count = 0;
  double prev = 0;
  for (size_t k = 0; k < r.time.size(); ++k) {
    if (r.time[k] < m.t90) continue;
    const double e = r.command[k] - r.output[k];
    if (e != 0) {
      if (prev != 0 && (e > 0) != (prev > 0)) ++count;
      prev = e;
    }
  }
  return count;
}

}  // namespace

StepMetrics ClosedLoopMetrics(const Response& r, const StepMetricsOptions& o) {
  if (r.diverged || r.time.size() < 3) {
    StepMetrics m;
    m.problem = r.diverged ? "the closed loop diverged" : "record too short";
    return m;
  }
  return ComputeStepMetrics(r.time, r.output, r.command.back(), 0, r.output.front(), o);
}

double TargetViolation(const StepMetrics& m, const RefineTargets& t) {
  if (!m.valid) return std::numeric_limits<double>::infinity();
  if (!m.rose) return kUnrisenCost;
  double cost = 0;
  cost += std::max(0.0, m.overshoot / t.overshoot - 1);
  cost += std::max(0.0, m.rise_time / t.rise_time - 1);
  cost += std::max(0.0, std::abs(m.relative_static_error) / t.static_error - 1);
  cost += m.settled ? std::max(0.0, m.settling_time / t.settling_time - 1) : kUnsettledCost;
  return cost;
}

RefineResult RefineGains(LoopPlant& plant, const LoopGains& start, const RefineTargets& targets,
                         const RefineOptions& options) {
  if (!(options.factor > 1) || !(options.duration > 0) || options.amplitude == 0 ||
      !(targets.rise_time > 0) || !(targets.overshoot > 0) || !(targets.settling_time > 0) ||
      !(targets.static_error > 0) || !(start.p > 0)) {
    throw TuneError(plant.Name() +
                    ": bad refinement options (targets and factor must be > 0, "
                    "factor > 1, the starting Kp > 0)");
  }
  RefineResult result;
  LoopGains gains = start;
  if (options.i_clamp > 0) gains.i_clamp = options.i_clamp;
  // the gains the type has no use for are zero and never raised
  const bool fixed[4] = {false, !HasIntegral(options.type), !HasDerivative(options.type), false};
  if (fixed[kKi]) gains.i = 0;
  if (fixed[kKd]) gains.d = 0;

  // one experiment
  struct Run {
    Response record;
    StepMetrics metrics;
    double cost;
  };
  auto run = [&](const LoopGains& g) {
    Run out;
    out.record = plant.ClosedLoopStep(g, options.amplitude, options.duration);
    out.metrics = ClosedLoopMetrics(out.record);
    out.cost = TargetViolation(out.metrics, targets);
    return out;
  };
  Run cur = run(gains);
  if (cur.record.diverged) {
    throw TuneError(plant.Name() + ": the closed loop diverges with the starting gains");
  }
  result.gains = gains;
  result.metrics = cur.metrics;
  double best_cost = cur.cost;
  bool blocked[4] = {fixed[0], fixed[1], fixed[2], fixed[3]};
  // gains kept earlier and then left: never returned to, or raise Kp / lower Kp (and the like)
  // would undo each other until max_rounds
  std::vector<LoopGains> left;

  for (int round = 0; round < options.max_rounds; ++round) {
    const StepMetrics& m = cur.metrics;
    RefineRound entry{gains, m, cur.cost, ""};

    // 1. which characteristic misses its target, in order, skipping gains that may not rise
    Gain action = kNone;
    bool failing = false;
    auto want = [&](bool miss, Gain g) {
      if (!miss) return;
      failing = true;
      if (action == kNone && !blocked[g]) action = g;
    };
    const bool overshoots = m.valid && m.overshoot > targets.overshoot;
    want(overshoots, kKd);
    want(overshoots && blocked[kKd], kLowerKp);
    want(!m.valid || !m.rose || m.rise_time > targets.rise_time, kKp);
    want(m.valid && std::abs(m.relative_static_error) > targets.static_error, kKi);
    const bool slow = m.valid && (!m.settled || m.settling_time > targets.settling_time);
    const bool ringing = m.valid && m.rose && Crossings(cur.record, m) >= 2;
    want(slow && ringing, kKd);
    want(slow && !ringing, kKp);
    if (!failing) {
      entry.action = ActionName(kNone);
      result.rounds.push_back(entry);
      result.met = true;
      break;
    }
    if (action == kNone) {
      entry.action = "stop: every gain that could help is at its limit";
      result.rounds.push_back(entry);
      break;
    }
    entry.action = ActionName(action);
    result.rounds.push_back(entry);

    // 2-4. change one gain
    LoopGains next = gains;
    const double rise =
        m.valid && m.rose ? std::max(m.rise_time, 10 * plant.SampleTime()) : options.duration / 4;
    switch (action) {
      case kKp:
        next.p *= options.factor;
        break;
      case kLowerKp:
        next.p /= options.factor;
        break;
      case kKd:
        next.d = next.d > 0 ? next.d * options.factor : next.p * rise / 10;
        break;
      case kKi:
        // an integral far slower than Kp / (10 · rise time) is raised to that at once
        next.i = std::max(next.i * options.factor, next.p / (10 * rise));
        break;
      case kNone:
        break;
    }
    bool revisits = SameGains(next, start);
    for (const LoopGains& g : left) revisits = revisits || SameGains(next, g);
    if (revisits) {
      result.rounds.back().action += " (refused: back to gains already tried)";
      blocked[action] = true;
      continue;
    }
    Run trial = run(next);

    // keep the change only when it helps the characteristic it was made for (or the total)
    bool improved = false;
    if (!trial.record.diverged && trial.metrics.valid) {
      const StepMetrics& t = trial.metrics;
      switch (action) {
        case kKd:
        case kLowerKp:
          improved = overshoots ? t.overshoot < m.overshoot * (1 - kMinImprovement)
                                : (t.settled && (!m.settled || t.settling_time < m.settling_time));
          break;
        case kKp:
          improved = t.rose && (!m.rose || t.rise_time < m.rise_time * (1 - kMinImprovement) ||
                                (t.settled && !m.settled));
          break;
        case kKi:
          improved = std::abs(t.static_error) < std::abs(m.static_error) * (1 - kMinImprovement);
          break;
        case kNone:
          break;
      }
      improved = improved || trial.cost < cur.cost * (1 - kMinImprovement);
    }
    if (!improved) {
      blocked[action] = true;
      continue;
    }
    for (int g = 0; g < 4; ++g) {
      if (g != action) blocked[g] = fixed[g];
    }
    left.push_back(gains);
    gains = next;
    cur = std::move(trial);
    if (cur.cost < best_cost) {
      best_cost = cur.cost;
      result.gains = gains;
      result.metrics = cur.metrics;
    }
  }
  if (!result.met && best_cost == 0) result.met = true;
  return result;
}

}  // namespace armenv::tune
