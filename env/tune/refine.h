// The paper's empirical tuning procedure (section 4.1, after Table 2) as an automatic search:
//   1. look which characteristic misses its target;
//   2. raise Kp to shorten the rise time T_m;
//   3. raise Kd to cut the overshoot D;
//   4. use Ki to remove the static error e_rp;
//   5. go back to 1 until every target is met.
// Each round runs one closed-loop step experiment and changes one gain by a factor. The order of
// checks puts overshoot (stability) first, then rise time, then static error, then settling:
//   overshoot > target                 => Kd *= factor
//   rise time > target (or no rise)    => Kp *= factor
//   |static error| > target            => Ki *= factor (at least Kp / (10 · rise time))
//   not settled in time, still ringing => Kd *= factor; creeping from one side => Ki *= factor
// A change that makes the loop diverge, or does not improve the characteristic it was made for,
// is undone and that gain is not raised again; the search stops when all targets are met, when
// no gain may be raised any more, or after max_rounds. The best gains seen are returned.
// The integral clamp is kept at `i_clamp` (the joint's effort limit by default, see the CLI).
// The controller type limits the gains that move: P refines Kp only (Ki = Kd = 0 from the start,
// overshoot is cut by lowering Kp), PI keeps Kd = 0, PD keeps Ki = 0, PID uses all three.
#pragma once

#include <string>
#include <vector>

#include "env/tune/loop_plant.h"
#include "env/tune/step_metrics.h"
#include "env/tune/zn_rules.h"

namespace armenv::tune {

struct RefineTargets {
  double rise_time = 0.5;      // s, at most
  double overshoot = 0.05;     // fraction of the step, at most
  double settling_time = 1.5;  // s, at most (5 % band)
  double static_error = 0.01;  // fraction of the step, at most
};

struct RefineOptions {
  double amplitude = 0.1;  // reference step (output units)
  double duration = 4;     // s per experiment
  double factor = 1.5;     // gain change per round
  int max_rounds = 60;
  double i_clamp = 0;  // integral clamp written into the gains (effort units)
  ControllerType type = ControllerType::kPID;  // which gains may be non-zero
};

struct RefineRound {
  LoopGains gains;
  StepMetrics metrics;
  double cost = 0;     // sum of the relative target violations (0 = all met)
  std::string action;  // what the next round changes, or "done"
};

struct RefineResult {
  LoopGains gains;      // the best gains seen
  StepMetrics metrics;  // their metrics
  bool met = false;     // every target met
  std::vector<RefineRound> rounds;
};

// (metrics, targets, duration of the record) => sum of relative violations (0 when all are met;
// +inf for an invalid or unrisen record)
[[nodiscard]] double TargetViolation(const StepMetrics& m, const RefineTargets& targets);

// (plant, starting gains, targets, options) => refined gains. Throws TuneError when the starting
// gains already diverge or the options are invalid.
[[nodiscard]] RefineResult RefineGains(LoopPlant& plant, const LoopGains& start,
                                       const RefineTargets& targets, const RefineOptions& options);

// (record, metrics options) => step metrics of a closed-loop record against its command
[[nodiscard]] StepMetrics ClosedLoopMetrics(const Response& r, const StepMetricsOptions& o = {});

}  // namespace armenv::tune
