// Ziegler–Nichols method 2 (the paper's section 4.2, Table 4): with the integral and derivative
// gains at zero, the proportional gain is raised until the closed loop oscillates in a sustained
// way; that gain is Ku and the oscillation's period Tu.
//
// Sustained oscillation is measured, not eyeballed: the record's alternating extrema (found with
// a small hysteresis, so noise does not create extrema) give peak-to-trough amplitudes a_k at
// times t_k; a least-squares line through ln a_k over the later part of the record gives the
// growth rate σ (1/s), and σ·Tu is the log change of the amplitude per period (0 = sustained,
// < 0 decaying, > 0 growing). The search doubles Kp from a start value until the oscillation no
// longer decays, then bisects between the last decaying and the first non-decaying gain, and
// interpolates σ·Tu = 0 between them.
#pragma once

#include <string>
#include <vector>

#include "env/tune/loop_plant.h"

namespace armenv::tune {

struct Oscillation {
  int extrema = 0;               // alternating extrema found after the start time
  bool oscillating = false;      // at least 4 usable extrema (two full periods)
  double period = 0;             // s, mean extremum-to-extremum distance × 2
  double growth_per_period = 0;  // ln(amplitude ratio) per period; -inf for a settled record
  double last_amplitude = 0;     // the last peak-to-trough distance
  bool settled = false;          // the last 20 % of the record moves by < 1e-3 of its range
};

// (times s (n), values (n), ignore samples before start_time, hysteresis as a fraction of the
// values' range) => oscillation measures. A record that is not oscillating (fewer than 4 usable
// extrema) and has settled gets growth -inf; a diverged record is the caller's to classify.
[[nodiscard]] Oscillation AnalyzeOscillation(const std::vector<double>& time,
                                             const std::vector<double>& values, double start_time,
                                             double hysteresis = 1e-6);

struct UltimateOptions {
  double amplitude = 0.1;             // reference step of each experiment (output units)
  double kp_start = 0.1;              // first gain tried, > 0
  double kp_max = 1e9;                // give up above this gain
  double duration = 20;               // s, first record length
  double max_duration = 200;          // s, records are lengthened up to this for slow oscillations
  double relative_tolerance = 1e-3;   // bisection stops at this relative width of [lo, hi]
  double sustained_tolerance = 0.05;  // |growth per period| at Ku counted as sustained
  int max_experiments = 80;
};

struct UltimateTrial {
  double kp = 0;
  double growth_per_period = 0;  // +inf when diverged, -inf when settled without oscillating
  double period = 0;
};

struct UltimateResult {
  double ku = 0;
  double tu = 0;                       // s
  double growth_per_period_at_ku = 0;  // of a confirmation run at ku (sustained: near 0)
  double period_in_samples = 0;        // Tu / sample time: a handful means a numerical limit
  std::vector<UltimateTrial> trials;   // every experiment, in order
};

// (plant, options) => Ku, Tu. Throws TuneError naming the plant when: no gain up to kp_max stops
// the oscillation from decaying; even kp_start oscillates without decaying and halving it 20 times
// does not help; the experiment budget runs out; the confirmation run at Ku is not sustained; the
// loop barely decays at Ku / 2 (nearly undamped at every gain).
[[nodiscard]] UltimateResult FindUltimateGain(LoopPlant& plant, const UltimateOptions& options);

}  // namespace armenv::tune
