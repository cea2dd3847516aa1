// One joint's tuning from start to end, as `armenv tune` runs it: the chosen method's experiments
// on a LoopPlant, the gains (always with an explicit integral clamp), and the step metrics of
// the starting and the tuned gains on the same closed-loop step.
#pragma once

#include <string>
#include <vector>

#include "env/tune/loop_plant.h"
#include "env/tune/reaction_curve.h"
#include "env/tune/refine.h"
#include "env/tune/step_metrics.h"
#include "env/tune/ultimate.h"
#include "env/tune/zn_rules.h"

namespace armenv::tune {

enum class TuneMethod { kZnStep, kZnUltimate, kRefine };

// "zn-step" | "zn-ultimate" | "refine" => method; throws std::invalid_argument otherwise
[[nodiscard]] TuneMethod ParseTuneMethod(const std::string& text);
[[nodiscard]] const char* TuneMethodName(TuneMethod method);

struct TuneOptions {
  TuneMethod method = TuneMethod::kZnStep;
  ControllerType type = ControllerType::kPID;
  double amplitude = 0.5;    // closed-loop reference step for the metrics and refine, rad
  double duration = 4;       // s of each closed-loop record
  double inner_damping = 0;  // N·m·s/rad kept in the loop by the ZN methods (see arm_plant.h)
  double actuator_lag = 0;   // s, the plant's actuator lag τ (arm_plant.h), for the report
  double open_loop_fraction = 0.02;  // zn-step: input step as a fraction of the effort limit
  double open_loop_duration = 0.5;   // s, first open-loop record (doubled while needed)
  double open_loop_max_duration = 32;
  double ultimate_amplitude = 0.05;  // zn-ultimate: reference step of the P-only runs, at most;
                                     // smaller at high gains so that Kp · step stays within a
                                     // quarter of the effort left over the hold torque (the
                                     // loop stays linear: a clamped loop has a limit cycle)
  double min_period_samples = 20;    // zn-ultimate: a shorter Tu is the integrator's limit
  UltimateOptions ultimate;          // kp_start/kp_max/durations of the search
  RefineTargets targets;
  int refine_rounds = 60;
};

struct JointTuning {
  std::string joint;
  TuneMethod method = TuneMethod::kZnStep;
  ControllerType type = ControllerType::kPID;
  double inner_damping = 0;
  double actuator_lag = 0;  // s
  ReactionCurve curve;      // zn-step
  UltimateResult ultimate;  // zn-ultimate
  RefineResult refine;      // refine
  StandardPid standard;     // the ZN rule's Kp, Ti, Td (ZN methods)
  LoopGains start;          // starting gains
  LoopGains tuned;          // result, i_clamp explicit
  StepMetrics start_metrics;
  StepMetrics tuned_metrics;
  // the tuned closed loop settles in the record and its oscillation (if any) decays
  bool tuned_stable = false;
  double tuned_growth_per_period = 0;
};

// (plant, starting gains, options) => the joint's tuning. The integral clamp of the result is
// the plant's effort limit (or 10 · Kp · amplitude when the effort is unlimited). Throws
// TuneError naming the plant when the method cannot apply.
[[nodiscard]] JointTuning TuneJoint(LoopPlant& plant, const LoopGains& start,
                                    const TuneOptions& options);

// (plant, gains, amplitude, duration) => metrics of one closed-loop step and whether the loop
// is stable and not oscillating (settled; any oscillation decays)
struct LoopCheck {
  StepMetrics metrics;
  bool stable = false;
  double growth_per_period = 0;
};
[[nodiscard]] LoopCheck CheckLoop(LoopPlant& plant, const LoopGains& gains, double amplitude,
                                  double duration);

}  // namespace armenv::tune

namespace armenv::tune {

// (tunings, label of the starting gains e.g. "paper") => a Markdown report: one line per joint
// with the method's findings (L, T, K or R; Ku, Tu; refinement rounds), then a table of the step
// metrics of the starting and the tuned gains, two rows per joint
[[nodiscard]] std::string TuningReportMarkdown(const std::vector<JointTuning>& tunings,
                                               const std::string& start_label);

// (metrics) => "rise s | overshoot % | settling s | static error" cells ("—" where undefined)
[[nodiscard]] std::string MetricsCells(const StepMetrics& m);

}  // namespace armenv::tune
