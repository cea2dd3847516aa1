#include "env/tune/ultimate.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "base/io/text_io.h"
#include "env/tune/reaction_curve.h"

namespace armenv::tune {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// amplitudes below this fraction of the largest one are numerical noise
constexpr double kAmplitudeFloor = 1e-9;
// a record with fewer extrema than this near the boundary is lengthened
constexpr int kWantedExtrema = 12;

struct Extremum {
  double time;
  double value;
};

// (samples around index k) => (time, value) of the parabola through k-1, k, k+1
Extremum Refine(const std::vector<double>& t, const std::vector<double>& v, int k) {
  const int n = static_cast<int>(v.size());
  if (k <= 0 || k >= n - 1) return {t[k], v[k]};
  const double y0 = v[k - 1], y1 = v[k], y2 = v[k + 1];
  const double denom = y0 - 2 * y1 + y2;
  if (denom == 0) return {t[k], v[k]};
  const double offset = std::clamp(0.5 * (y0 - y2) / denom, -0.5, 0.5);
  const double h = 0.5 * (t[k + 1] - t[k - 1]);
  return {t[k] + offset * h, y1 - 0.25 * (y0 - y2) * offset};
}

}  // namespace

Oscillation AnalyzeOscillation(const std::vector<double>& time, const std::vector<double>& values,
                               double start_time, double hysteresis) {
  Oscillation o;
  const int n = static_cast<int>(std::min(time.size(), values.size()));
  int first = 0;
  while (first < n && time[first] < start_time) ++first;
  if (n - first < 5) return o;
  double lo = values[first], hi = values[first];
  for (int k = first; k < n; ++k) {
    lo = std::min(lo, values[k]);
    hi = std::max(hi, values[k]);
  }
  const double range = hi - lo;
  if (!(range > 0)) {
    o.settled = true;
    o.growth_per_period = -kInf;
    return o;
  }
  // settled: the last 20 % barely moves
  const int tail = n - (n - first) / 5;
  double t_lo = values[tail], t_hi = values[tail];
  for (int k = tail; k < n; ++k) {
    t_lo = std::min(t_lo, values[k]);
    t_hi = std::max(t_hi, values[k]);
  }
  o.settled = t_hi - t_lo < 1e-3 * range;

  // alternating extrema with hysteresis
  const double h = hysteresis * range;
  std::vector<Extremum> ext;
  int dir = 0;  // +1 rising, -1 falling, 0 unknown
  int cand = first;
  for (int k = first + 1; k < n; ++k) {
    const double v = values[k];
    if (dir == 0) {
      if (v > values[cand] + h) dir = 1;
      if (v < values[cand] - h) dir = -1;
      cand = k;
    } else if (dir > 0) {
      if (v >= values[cand]) {
        cand = k;
      } else if (v < values[cand] - h) {
        ext.push_back(Refine(time, values, cand));
        dir = -1;
        cand = k;
      }
    } else {
      if (v <= values[cand]) {
        cand = k;
      } else if (v > values[cand] + h) {
        ext.push_back(Refine(time, values, cand));
        dir = 1;
        cand = k;
      }
    }
  }
  o.extrema = static_cast<int>(ext.size());

  // peak-to-trough amplitudes above the numerical floor
  std::vector<double> amp_t, amp_ln;
  double a_max = 0;
  for (size_t j = 0; j + 1 < ext.size(); ++j) {
    a_max = std::max(a_max, std::abs(ext[j + 1].value - ext[j].value));
  }
  for (size_t j = 0; j + 1 < ext.size(); ++j) {
    const double a = std::abs(ext[j + 1].value - ext[j].value);
    if (!(a > kAmplitudeFloor * a_max)) break;
    amp_t.push_back(0.5 * (ext[j].time + ext[j + 1].time));
    amp_ln.push_back(std::log(a));
    o.last_amplitude = a;
  }
  // skip the first half-cycle (the step's transient), fit the later two thirds
  const int usable = static_cast<int>(amp_t.size()) - 1;
  if (usable < 3) {
    o.growth_per_period = o.settled ? -kInf : 0;
    return o;
  }
  o.oscillating = true;
  const int fit_first = 1 + usable / 3;
  const int count = static_cast<int>(amp_t.size()) - fit_first;
  double mt = 0, ml = 0;
  for (int j = fit_first; j < static_cast<int>(amp_t.size()); ++j) {
    mt += amp_t[j];
    ml += amp_ln[j];
  }
  mt /= count;
  ml /= count;
  double sxx = 0, sxy = 0;
  for (int j = fit_first; j < static_cast<int>(amp_t.size()); ++j) {
    sxx += (amp_t[j] - mt) * (amp_t[j] - mt);
    sxy += (amp_t[j] - mt) * (amp_ln[j] - ml);
  }
  const double sigma = sxx > 0 ? sxy / sxx : 0;
  // period: twice the mean extremum spacing over the fitted part
  const double span = amp_t.back() - amp_t[fit_first];
  o.period = count > 1 ? 2 * span / (count - 1) : 0;
  o.growth_per_period = sigma * o.period;
  return o;
}

UltimateResult FindUltimateGain(LoopPlant& plant, const UltimateOptions& options) {
  if (!(options.kp_start > 0) || !(options.kp_max > options.kp_start) || !(options.duration > 0) ||
      !(options.max_duration >= options.duration) || !(options.amplitude != 0) ||
      !std::isfinite(options.amplitude)) {
    throw TuneError(plant.Name() + ": bad ultimate-gain search options");
  }
  UltimateResult result;
  int budget = options.max_experiments;

  // one P-only experiment => growth per period (and its period)
  auto trial = [&](double kp) {
    LoopGains g;
    g.p = kp;
    double duration = options.duration;
    UltimateTrial tr;
    tr.kp = kp;
    for (;;) {
      if (budget-- <= 0) {
        throw TuneError(plant.Name() + ": the ultimate-gain search ran out of its " +
                        std::to_string(options.max_experiments) + " experiments");
      }
      const Response r = plant.ClosedLoopStep(g, options.amplitude, duration);
      if (r.diverged) {
        tr.growth_per_period = kInf;
        break;
      }
      const Oscillation o = AnalyzeOscillation(r.time, r.output, 0);
      const bool can_extend = duration * 2 <= options.max_duration;
      if (!o.oscillating && !o.settled && can_extend) {
        duration *= 2;  // too slow to judge: record longer
        continue;
      }
      if (o.oscillating && o.extrema < kWantedExtrema && !o.settled &&
          std::abs(o.growth_per_period) < 0.5 && can_extend) {
        duration *= 2;  // near the boundary: want more periods for an accurate rate
        continue;
      }
      if (!o.oscillating && !o.settled && o.extrema >= 2) {
        throw TuneError(plant.Name() + ": at Kp = " + FormatDouble(kp) + " the record of " +
                        FormatDouble(duration) +
                        " s holds too few periods to judge the oscillation; allow longer records");
      }
      // not oscillating: an overdamped (decaying) response
      tr.growth_per_period = o.oscillating ? o.growth_per_period : -kInf;
      tr.period = o.period;
      break;
    }
    result.trials.push_back(tr);
    return tr;
  };

  // bracket the boundary between decaying (< 0) and non-decaying (>= 0)
  UltimateTrial lo, hi;
  UltimateTrial t0 = trial(options.kp_start);
  if (t0.growth_per_period >= 0) {
    hi = t0;
    bool found = false;
    for (int k = 0; k < 20 && !found; ++k) {
      UltimateTrial t = trial(hi.kp / 2);
      if (t.growth_per_period < 0) {
        lo = t;
        found = true;
      } else {
        hi = t;
      }
    }
    if (!found) {
      throw TuneError(plant.Name() +
                      ": the P-only loop oscillates without decaying at every gain "
                      "tried, down to Kp = " +
                      FormatDouble(hi.kp) +
                      " (no damping: every gain is marginal, there is no ultimate gain)");
    }
  } else {
    lo = t0;
    for (;;) {
      const double kp = lo.kp * 2;
      if (kp > options.kp_max) {
        throw TuneError(plant.Name() + ": the P-only loop still decays at Kp = " +
                        FormatDouble(lo.kp) + " (search limit " + FormatDouble(options.kp_max) +
                        "): no sustained oscillation, so no ultimate gain below the limit");
      }
      UltimateTrial t = trial(kp);
      if (t.growth_per_period >= 0) {
        hi = t;
        break;
      }
      lo = t;
    }
  }

  // bisection
  while ((hi.kp - lo.kp) > options.relative_tolerance * hi.kp) {
    UltimateTrial t = trial(0.5 * (lo.kp + hi.kp));
    (t.growth_per_period < 0 ? lo : hi) = t;
  }
  double ku = 0.5 * (lo.kp + hi.kp);
  if (std::isfinite(lo.growth_per_period) && std::isfinite(hi.growth_per_period) &&
      hi.growth_per_period > lo.growth_per_period) {
    ku = lo.kp +
         (hi.kp - lo.kp) * (-lo.growth_per_period) / (hi.growth_per_period - lo.growth_per_period);
  }

  // confirmation run at Ku: the oscillation must be sustained, and it gives Tu
  const UltimateTrial at = trial(ku);
  if (!(std::abs(at.growth_per_period) <= options.sustained_tolerance) || !(at.period > 0)) {
    throw TuneError(plant.Name() + ": the oscillation at Kp = " + FormatDouble(ku) +
                    " is not sustained (log amplitude change per period " +
                    FormatDouble(at.growth_per_period) + ")");
  }
  // a real boundary: at half the gain the loop must clearly decay (an undamped loop is
  // marginal at every gain and has no ultimate gain)
  const UltimateTrial half = trial(ku / 2);
  if (!(half.growth_per_period < -options.sustained_tolerance)) {
    throw TuneError(plant.Name() +
                    ": the P-only loop barely decays even at Kp = " + FormatDouble(ku / 2) +
                    " (log amplitude change per period " + FormatDouble(half.growth_per_period) +
                    "): it is nearly undamped at every gain, so there is no ultimate gain");
  }
  result.ku = ku;
  result.tu = at.period;
  result.growth_per_period_at_ku = at.growth_per_period;
  result.period_in_samples = at.period / plant.SampleTime();
  return result;
}

}  // namespace armenv::tune
