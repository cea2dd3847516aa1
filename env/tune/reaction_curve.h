// Ziegler–Nichols method 1 (the paper's section 4.2, Fig. 8): from an open-loop step response,
// the tangent at the inflection point (the point of maximum slope) gives the apparent delay L
// (where it crosses the initial value) and, for a self-regulating process, the time constant T
// (the time it takes to go from the initial to the final value) and the gain K = Δy / Δu.
//
// Integrating processes (a joint with viscous damping but no spring: torque → velocity → position)
// have no final value; their slope rises to a constant. Then the tangent is the asymptote the
// slope converges to, and Ziegler and Nichols' reaction-rate form R = slope / Δu replaces K / T
// (zn_rules.h). A record whose slope is still growing at its end (an unstable operating point or
// an undamped double integrator) has no inflection point and is rejected with that reason.
#pragma once

#include <stdexcept>
#include <string>

#include "env/tune/loop_plant.h"
#include "env/tune/zn_rules.h"

namespace armenv::tune {

// a tuning experiment that cannot give a result; what() names the loop and the reason
class TuneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class ProcessKind { kSelfRegulating, kIntegrating };

struct ReactionCurve {
  ProcessKind kind = ProcessKind::kSelfRegulating;
  double step = 0;              // input step Δu
  double initial = 0;           // y0
  double inflection_time = 0;   // s, where the tangent touches
  double inflection_value = 0;  // y there
  double slope = 0;             // tangent slope, output units per s
  double normalized_slope = 0;  // R = slope / Δu
  double delay = 0;             // L, s
  double gain = 0;              // K = (y_final - y0) / Δu (self-regulating only)
  double time_constant = 0;     // T, s (self-regulating only)
  double final_value = 0;       // y_final (self-regulating only)
};

struct ReactionCurveOptions {
  // half-width of the central difference used for the slope, samples (raise it for noisy
  // records: the slope is then averaged over 2 · half-width samples)
  int derivative_half_width = 1;
  // a self-regulating record's tail must vary by less than this fraction of the displacement
  double settled_fraction = 0.05;
  // an integrating record's slope must change by less than this fraction over its last 20 %
  double converged_slope_fraction = 0.05;
};

// (open-loop record, input step Δu, options) => the fitted curve. Throws TuneError when the record
// diverged, did not move, has no inflection point, did not settle, or gives L <= 0.
[[nodiscard]] ReactionCurve FitReactionCurve(const Response& response, double du,
                                             const ReactionCurveOptions& options = {});

// (curve, controller type) => Table 3 gains (the K/T form for a self-regulating curve, the
// reaction-rate form for an integrating one; both agree when R = K / T)
[[nodiscard]] StandardPid ReactionCurveGains(const ReactionCurve& curve, ControllerType type);

}  // namespace armenv::tune
