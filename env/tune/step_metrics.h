// Step-response characteristics of the paper's section 4.1 (Fig. 7), computed from a recorded
// response: rise time (10–90 %), overshoot, settling time (5 % band) and static error.
//
// Definitions (chosen to be robust to measurement noise and to non-monotonic responses):
//   y0      initial value: `initial` when given, else the first sample.
//   y_final final value: the mean of the samples in the last `final_window` fraction of the
//           record (a mean, so zero-mean noise does not move it).
//   A       step amplitude y_final - y0; the normalised response is z(t) = (y(t) - y0) / A, so
//           steps up and down are treated alike.
//   rise time     t90 - t10, where t90 is the first time z reaches 0.9 and t10 the last time
//                 before t90 that z was at or below 0.1 (crossings linearly interpolated). Taking
//                 the last 0.1-crossing before t90 ignores noise and dips (non-minimum-phase
//                 undershoot) before the real rise; for a monotonic response it is the usual
//                 first-crossing definition.
//   overshoot     max(0, max z - 1), a fraction of A (0.25 = 25 %): how far the response went
//                 past its final value. `peak` and `peak_time` give where.
//   settling time the time after which |y - y_final| stays within `band`·|A| (5 % in the paper,
//                 whose "5 % of the final value" is this band for a step from zero); it is the
//                 interpolated instant of the last exit from the band. A response whose last
//                 `final_window` is not inside the band is not settled (settled = false).
//   static error  reference - y_final (the paper's e_rp: final value vs the input), plus the
//                 same relative to the commanded step (reference - y0).
// Times are measured from `step_time`. `smoothing` > 1 applies a centred moving median of that
// many samples before the metrics (for noisy records); 1 uses the samples as they are.
#pragma once

#include <string>
#include <vector>

namespace armenv::tune {

struct StepMetricsOptions {
  double rise_low = 0.1;      // rise time starts at this fraction of the step
  double rise_high = 0.9;     // and ends at this one
  double band = 0.05;         // settling band, fraction of the step amplitude
  double final_window = 0.1;  // fraction of the record (from its end) averaged for y_final
  int smoothing = 1;          // moving-median width in samples (odd; 1 = none)
};

struct StepMetrics {
  bool valid = false;                // false when the record cannot give metrics (see `problem`)
  std::string problem;               // why not valid
  double initial = 0;                // y0
  double final_value = 0;            // y_final
  double reference = 0;              // the commanded value
  double amplitude = 0;              // y_final - y0
  bool rose = false;                 // the response reached rise_high (rise_time is meaningful)
  double rise_time = 0;              // s (t90 - t10)
  double t10 = 0;                    // s from step_time
  double t90 = 0;                    // s from step_time
  double overshoot = 0;              // fraction of |amplitude|, >= 0
  double peak = 0;                   // most extreme value in the step direction
  double peak_time = 0;              // s from step_time
  bool settled = false;              // the end of the record lies in the band
  double settling_time = 0;          // s from step_time (only when settled)
  double static_error = 0;           // reference - y_final
  double relative_static_error = 0;  // static_error / (reference - y0); 0 when no step commanded
};

// (time s (n), output (n), reference, step_time s, initial or NaN for the first sample,
//  options) => metrics. Throws std::invalid_argument when the arrays differ in length, hold
// fewer than 3 samples, are not finite, or time does not increase. A record without a usable
// step (|A| below 1e-12 of the output's scale) gives valid = false with the reason.
[[nodiscard]] StepMetrics ComputeStepMetrics(const std::vector<double>& time,
                                             const std::vector<double>& output, double reference,
                                             double step_time, double initial,
                                             const StepMetricsOptions& options = {});

// (values, odd width) => centred moving median (edges use the samples available)
[[nodiscard]] std::vector<double> MovingMedian(const std::vector<double>& values, int width);

}  // namespace armenv::tune
