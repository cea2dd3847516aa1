#include "env/tune/step_metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace armenv::tune {
namespace {

// (t0, v0, t1, v1, level) => time where the segment crosses `level` (linear interpolation)
double Crossing(double t0, double v0, double t1, double v1, double level) {
  if (v1 == v0) return t1;
  const double s = std::clamp((level - v0) / (v1 - v0), 0.0, 1.0);
  return t0 + s * (t1 - t0);
}

}  // namespace

std::vector<double> MovingMedian(const std::vector<double>& values, int width) {
  if (width <= 1 || values.size() < 3) return values;
  if (width % 2 == 0) ++width;
  const int half = width / 2;
  const int n = static_cast<int>(values.size());
  std::vector<double> out(values.size());
  std::vector<double> window;
  window.reserve(width);
  for (int k = 0; k < n; ++k) {
    const int lo = std::max(0, k - half);
    const int hi = std::min(n - 1, k + half);
    window.assign(values.begin() + lo, values.begin() + hi + 1);
    auto mid = window.begin() + window.size() / 2;
    std::nth_element(window.begin(), mid, window.end());
    out[k] = *mid;
  }
  return out;
}

StepMetrics ComputeStepMetrics(const std::vector<double>& time, const std::vector<double>& output,
                               double reference, double step_time, double initial,
                               const StepMetricsOptions& options) {
  // input checks
  if (time.size() != output.size()) {
    throw std::invalid_argument("step metrics: time has " + std::to_string(time.size()) +
                                " samples, output has " + std::to_string(output.size()));
  }
  if (time.size() < 3) {
    throw std::invalid_argument("step metrics: expected at least 3 samples, got " +
                                std::to_string(time.size()));
  }
  for (size_t k = 0; k < time.size(); ++k) {
    if (!std::isfinite(time[k]) || !std::isfinite(output[k])) {
      throw std::invalid_argument("step metrics: non-finite sample at index " + std::to_string(k));
    }
    if (k > 0 && !(time[k] > time[k - 1])) {
      throw std::invalid_argument("step metrics: time does not increase at index " +
                                  std::to_string(k));
    }
  }
  if (!std::isfinite(reference) || !std::isfinite(step_time)) {
    throw std::invalid_argument("step metrics: reference and step time must be finite");
  }
  if (!(options.rise_low > 0 && options.rise_low < options.rise_high && options.rise_high < 1) ||
      !(options.band > 0 && options.band < 1) ||
      !(options.final_window > 0 && options.final_window <= 0.5)) {
    throw std::invalid_argument("step metrics: options out of range");
  }

  const std::vector<double> y = MovingMedian(output, options.smoothing);
  const int n = static_cast<int>(y.size());
  StepMetrics m;
  m.reference = reference;

  // samples from the step on
  int first = 0;
  while (first < n && time[first] < step_time) ++first;
  if (n - first < 3) {
    m.problem = "fewer than 3 samples after the step time";
    return m;
  }
  m.initial = std::isfinite(initial) ? initial : y[first];

  // final value: mean over the last window of the record
  const double t_end = time[n - 1];
  const double t_window = t_end - options.final_window * (t_end - time[first]);
  double sum = 0;
  int count = 0;
  int window_first = n - 1;
  for (int k = n - 1; k >= first && (time[k] >= t_window || count < 1); --k) {
    sum += y[k];
    ++count;
    window_first = k;
  }
  m.final_value = sum / count;
  m.amplitude = m.final_value - m.initial;
  m.static_error = reference - m.final_value;
  const double commanded = reference - m.initial;
  m.relative_static_error = commanded != 0 ? m.static_error / commanded : 0;

  double scale = std::abs(m.initial) + std::abs(m.final_value);
  for (int k = first; k < n; ++k) scale = std::max(scale, std::abs(y[k]));
  if (!(std::abs(m.amplitude) > 1e-12 * std::max(scale, 1e-300))) {
    m.problem = "the response has no step (final value equals the initial value)";
    return m;
  }

  // normalised response z in [0 .. 1] for a perfect step
  std::vector<double> z(n);
  for (int k = 0; k < n; ++k) z[k] = (y[k] - m.initial) / m.amplitude;

  // rise: first reach of rise_high, then the last rise_low crossing before it
  int k90 = -1;
  for (int k = first; k < n; ++k) {
    if (z[k] >= options.rise_high) {
      k90 = k;
      break;
    }
  }
  if (k90 >= 0) {
    m.rose = true;
    m.t90 = k90 == first
                ? time[first]
                : Crossing(time[k90 - 1], z[k90 - 1], time[k90], z[k90], options.rise_high);
    int k10 = -1;  // last sample at or below rise_low before k90
    for (int k = k90; k >= first; --k) {
      if (z[k] <= options.rise_low) {
        k10 = k;
        break;
      }
    }
    if (k10 < 0) {
      m.t10 = time[first];
    } else {
      m.t10 = Crossing(time[k10], z[k10], time[k10 + 1], z[k10 + 1], options.rise_low);
    }
    m.t10 -= step_time;
    m.t90 -= step_time;
    m.rise_time = m.t90 - m.t10;
  }

  // overshoot: the extreme past the final value, in the step direction
  int k_peak = first;
  for (int k = first; k < n; ++k) {
    if (z[k] > z[k_peak]) k_peak = k;
  }
  m.peak = y[k_peak];
  m.peak_time = time[k_peak] - step_time;
  m.overshoot = std::max(0.0, z[k_peak] - 1.0);

  // settling: the last exit from the band; the final window must lie inside it
  auto outside = [&](int k) { return std::abs(z[k] - 1.0) > options.band; };
  m.settled = true;
  for (int k = window_first; k < n; ++k) {
    if (outside(k)) m.settled = false;
  }
  if (m.settled) {
    int last_out = -1;
    for (int k = n - 1; k >= first; --k) {
      if (outside(k)) {
        last_out = k;
        break;
      }
    }
    if (last_out < 0) {
      m.settling_time = 0;
    } else {
      // interpolate the band edge crossing between last_out and the next sample
      const double level = z[last_out] > 1.0 ? 1.0 + options.band : 1.0 - options.band;
      m.settling_time =
          Crossing(time[last_out], z[last_out], time[last_out + 1], z[last_out + 1], level) -
          step_time;
    }
  }
  m.valid = true;
  return m;
}

}  // namespace armenv::tune
