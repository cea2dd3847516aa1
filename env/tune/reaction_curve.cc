#include "env/tune/reaction_curve.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "base/io/text_io.h"

namespace armenv::tune {

ReactionCurve FitReactionCurve(const Response& response, double du,
                               const ReactionCurveOptions& options) {
  const std::vector<double>& t = response.time;
  const std::vector<double>& y = response.output;
  const int n = static_cast<int>(y.size());
  if (response.diverged) throw TuneError("the open-loop response diverged: " + response.note);
  if (n < 20 || t.size() != y.size()) {
    throw TuneError("the open-loop record is too short (" + std::to_string(n) + " samples)");
  }
  if (!std::isfinite(du) || du == 0) throw TuneError("the input step must be finite and non-zero");

  ReactionCurve c;
  c.step = du;
  c.initial = y[0];
  const double displacement = y[n - 1] - y[0];
  if (!(std::abs(displacement) > 0)) throw TuneError("the output did not move");
  const double dir = displacement > 0 ? 1 : -1;

  // slope by central differences
  const int w = std::max(1, options.derivative_half_width);
  if (n < 4 * w + 20) throw TuneError("the open-loop record is too short for the slope window");
  std::vector<double> slope(n, 0.0);
  for (int k = w; k + w < n; ++k) {
    slope[k] = (y[k + w] - y[k - w]) / (t[k + w] - t[k - w]);
  }
  const int last = n - 1 - w;  // last index with a slope
  int m = w;
  for (int k = w; k <= last; ++k) {
    if (dir * slope[k] > dir * slope[m]) m = k;
  }
  const double s_max = dir * slope[m];
  if (!(s_max > 0)) throw TuneError("the output has no slope in the direction it moved");

  // after the steepest point, does the slope fall away (inflection) or converge (integrating)?
  double s_after_min = s_max;
  for (int k = m; k <= last; ++k) s_after_min = std::min(s_after_min, dir * slope[k]);
  const bool falls = s_after_min < 0.5 * s_max;
  const int tail_first = last - (last - w) / 5;  // the last 20 % of the slopes

  double tangent_t, tangent_y, tangent_s;
  if (falls) {
    // self-regulating: tangent at the inflection, final value from the tail
    const int tail = std::max(n - n / 10, 0);
    double lo = y[tail], hi = y[tail], sum = 0;
    for (int k = tail; k < n; ++k) {
      lo = std::min(lo, y[k]);
      hi = std::max(hi, y[k]);
      sum += y[k];
    }
    c.final_value = sum / (n - tail);
    const double moved = c.final_value - c.initial;
    if (hi - lo > options.settled_fraction * std::abs(moved)) {
      throw TuneError("the open-loop response did not settle within the record (tail varies by " +
                      FormatDouble(hi - lo) + ", " +
                      FormatDouble(100 * (hi - lo) / std::abs(moved)) +
                      " % of the displacement); record longer");
    }
    c.kind = ProcessKind::kSelfRegulating;
    tangent_t = t[m];
    tangent_y = y[m];
    tangent_s = slope[m];
    c.gain = moved / du;
    c.time_constant = moved / tangent_s;
  } else {
    // integrating: the slope must have converged over the tail of the record
    double s_lo = dir * slope[tail_first], s_hi = s_lo;
    for (int k = tail_first; k <= last; ++k) {
      s_lo = std::min(s_lo, dir * slope[k]);
      s_hi = std::max(s_hi, dir * slope[k]);
    }
    if (s_hi - s_lo > options.converged_slope_fraction * s_hi) {
      throw TuneError(
          "the open-loop response has no inflection point: its slope still grows by " +
          FormatDouble(100 * (s_hi - s_lo) / s_hi) +
          " % over the last 20 % of the record (an unstable operating point or an undamped "
          "double integrator); the S-curve method does not apply");
    }
    c.kind = ProcessKind::kIntegrating;
    tangent_t = t[last];
    tangent_y = y[last];
    tangent_s = slope[last];
  }

  // the tangent's crossing of the initial value gives the delay
  c.inflection_time = tangent_t;
  c.inflection_value = tangent_y;
  c.slope = tangent_s;
  c.normalized_slope = tangent_s / du;
  c.delay = tangent_t - (tangent_y - c.initial) / tangent_s - t[0];
  if (!(c.delay > 0)) {
    throw TuneError("the tangent at the inflection point gives no delay (L = " +
                    FormatDouble(c.delay) + " s); the S-curve rules need L > 0");
  }
  return c;
}

StandardPid ReactionCurveGains(const ReactionCurve& curve, ControllerType type) {
  if (curve.kind == ProcessKind::kSelfRegulating) {
    return ZieglerNicholsStep(type, curve.gain, curve.time_constant, curve.delay);
  }
  return ZieglerNicholsSlope(type, curve.normalized_slope, curve.delay);
}

}  // namespace armenv::tune
