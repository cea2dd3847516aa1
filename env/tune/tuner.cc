#include "env/tune/tuner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "base/io/text_io.h"

namespace armenv::tune {
namespace {

// how often the open-loop test may be repeated (longer record or smaller step)
constexpr int kOpenLoopTries = 8;
// zn-ultimate: the P-only step is at most this share of the effort left over the hold torque
constexpr double kUltimateEffortShare = 0.25;

// (plant, kp) => the integral clamp written with the gains
double IntegralClamp(const LoopPlant& plant, double kp, double amplitude) {
  const double limit = plant.EffortLimit();
  return std::isfinite(limit) ? limit : 10 * std::abs(kp * amplitude);
}

LoopGains FromStandard(const StandardPid& s, double inner_damping) {
  const ParallelPid p = ToParallel(s);
  LoopGains g;
  g.p = p.p;
  g.i = p.i;
  g.d = inner_damping + p.d;
  g.antiwindup = true;
  return g;
}

}  // namespace

TuneMethod ParseTuneMethod(const std::string& text) {
  if (text == "zn-step") return TuneMethod::kZnStep;
  if (text == "zn-ultimate") return TuneMethod::kZnUltimate;
  if (text == "refine") return TuneMethod::kRefine;
  throw std::invalid_argument("method must be zn-step, zn-ultimate or refine, got '" + text + "'");
}

const char* TuneMethodName(TuneMethod method) {
  switch (method) {
    case TuneMethod::kZnStep:
      return "zn-step";
    case TuneMethod::kZnUltimate:
      return "zn-ultimate";
    case TuneMethod::kRefine:
      return "refine";
  }
  return "?";
}

LoopCheck CheckLoop(LoopPlant& plant, const LoopGains& gains, double amplitude, double duration) {
  LoopCheck c;
  const Response r = plant.ClosedLoopStep(gains, amplitude, duration);
  c.metrics = ClosedLoopMetrics(r);
  if (r.diverged || !c.metrics.valid) return c;
  const Oscillation o = AnalyzeOscillation(r.time, r.output, 0);
  c.growth_per_period = o.growth_per_period;
  c.stable = c.metrics.settled && (!o.oscillating || o.growth_per_period < 0);
  return c;
}

JointTuning TuneJoint(LoopPlant& plant, const LoopGains& start, const TuneOptions& options) {
  JointTuning t;
  t.joint = plant.Name();
  t.method = options.method;
  t.type = options.type;
  t.start = start;
  t.inner_damping = options.inner_damping;
  t.actuator_lag = options.actuator_lag;
  if (options.method != TuneMethod::kRefine && options.type == ControllerType::kPD) {
    throw std::invalid_argument(plant.Name() + ": " + TuneMethodName(options.method) +
                                ": Ziegler-Nichols' Tables 3 and 4 have no PD rule (P, PI or PID; "
                                "refine supports PD)");
  }

  switch (options.method) {
    case TuneMethod::kZnStep: {
      // open-loop torque step: lengthen the record while the slope has not converged, halve the
      // step when the joint leaves its safe range first
      const double limit = plant.EffortLimit();
      const double hold = std::abs(plant.HoldEffort());
      double du = std::isfinite(limit)
                      ? std::min(options.open_loop_fraction * limit, 0.9 * (limit - hold))
                      : options.open_loop_fraction * std::max(1.0, std::abs(start.p));
      if (!(du > 0)) {
        throw TuneError(plant.Name() +
                        ": holding the operating point takes the whole effort "
                        "limit; no room for an open-loop step");
      }
      double duration = options.open_loop_duration;
      std::string last_error;
      bool fitted = false;
      for (int k = 0; k < kOpenLoopTries && !fitted; ++k) {
        const Response r = plant.OpenLoopStep(du, duration);
        try {
          if (!r.note.empty()) throw TuneError(r.note);
          t.curve = FitReactionCurve(r, du);
          fitted = true;
        } catch (const TuneError& e) {
          last_error = e.what();
          if (!r.note.empty() && !r.diverged) {
            du /= 2;
          } else if (duration * 2 <= options.open_loop_max_duration) {
            duration *= 2;
          } else {
            break;
          }
        }
      }
      if (!fitted) {
        throw TuneError(plant.Name() + ": Ziegler-Nichols step method: " + last_error +
                        (options.inner_damping == 0
                             ? " (no inner damping was used: see --inner-damping)"
                             : ""));
      }
      t.standard = ReactionCurveGains(t.curve, options.type);
      t.tuned = FromStandard(t.standard, options.inner_damping);
      break;
    }
    case TuneMethod::kZnUltimate: {
      UltimateOptions u = options.ultimate;
      u.amplitude = options.ultimate_amplitude;
      // P-only (plus the inner damping, when one is kept), with a step small enough that the
      // effort clamp stays out of the loop
      struct WithDamping : LoopPlant {
        LoopPlant* inner;
        double damping;
        std::string Name() const override { return inner->Name(); }
        double SampleTime() const override { return inner->SampleTime(); }
        double OperatingPoint() const override { return inner->OperatingPoint(); }
        double EffortLimit() const override { return inner->EffortLimit(); }
        double HoldEffort() const override { return inner->HoldEffort(); }
        Response OpenLoopStep(double du, double d) override { return inner->OpenLoopStep(du, d); }
        Response ClosedLoopStep(const LoopGains& g, double a, double d) override {
          LoopGains with = g;
          with.d += damping;
          const double room = EffortLimit() - std::abs(HoldEffort());
          if (std::isfinite(room) && room > 0 && g.p * std::abs(a) > kUltimateEffortShare * room) {
            a = std::copysign(kUltimateEffortShare * room / g.p, a);
          }
          return inner->ClosedLoopStep(with, a, d);
        }
      } damped;
      damped.inner = &plant;
      damped.damping = options.inner_damping;
      const std::string hint =
          options.actuator_lag > 0
              ? " (with an actuator lag of " + FormatDouble(options.actuator_lag) + " s)"
              : " (a rigid joint without actuator lag has no ultimate gain: give --actuator-lag, "
                "or use zn-step or refine)";
      try {
        t.ultimate = FindUltimateGain(damped, u);
      } catch (const TuneError& e) {
        throw TuneError(std::string(e.what()) + hint);
      }
      if (t.ultimate.period_in_samples < options.min_period_samples) {
        const std::string why =
            options.actuator_lag > 0
                ? ": fewer than " + FormatDouble(options.min_period_samples) +
                      " samples per period are too few to trust (raise --actuator-lag, now " +
                      FormatDouble(options.actuator_lag) + " s, or lower the timestep)"
                : ": that is the integrator's stability limit, not a property of the joint" + hint;
        throw TuneError(plant.Name() + ": the P-only loop first oscillates at Kp = " +
                        FormatDouble(t.ultimate.ku) + " with a period of " +
                        FormatDouble(t.ultimate.period_in_samples) + " physics steps" + why);
      }
      t.standard = ZieglerNicholsUltimate(options.type, t.ultimate.ku, t.ultimate.tu);
      t.tuned = FromStandard(t.standard, options.inner_damping);
      break;
    }
    case TuneMethod::kRefine: {
      RefineOptions r;
      r.amplitude = options.amplitude;
      r.duration = options.duration;
      r.max_rounds = options.refine_rounds;
      r.i_clamp = IntegralClamp(plant, start.p, options.amplitude);
      r.type = options.type;
      t.refine = RefineGains(plant, start, options.targets, r);
      t.tuned = t.refine.gains;
      break;
    }
  }
  t.tuned.i_clamp = IntegralClamp(plant, t.tuned.p, options.amplitude);
  t.tuned.antiwindup = true;

  // the starting and the tuned gains on the same step
  const LoopCheck before = CheckLoop(plant, start, options.amplitude, options.duration);
  const LoopCheck after = CheckLoop(plant, t.tuned, options.amplitude, options.duration);
  t.start_metrics = before.metrics;
  t.tuned_metrics = after.metrics;
  t.tuned_stable = after.stable;
  t.tuned_growth_per_period = after.growth_per_period;
  return t;
}

}  // namespace armenv::tune

namespace armenv::tune {
namespace {

// (value, significant digits) => short fixed text for reports
std::string Short(double v, int digits = 4) {
  if (!std::isfinite(v)) return FormatDouble(v);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string GainCells(const LoopGains& g) {
  return Short(g.p, 5) + " | " + Short(g.i, 5) + " | " + Short(g.d, 5) + " | " +
         Short(g.i_clamp, 5);
}

}  // namespace

std::string MetricsCells(const StepMetrics& m) {
  if (!m.valid) return "— | — | — | —";
  std::string s;
  s += m.rose ? Short(m.rise_time, 3) : std::string("—");
  s += " | " + Short(100 * m.overshoot, 3);
  s += " | " + (m.settled ? Short(m.settling_time, 3) : std::string("not settled"));
  s += " | " + Short(m.static_error, 3);
  return s;
}

std::string TuningReportMarkdown(const std::vector<JointTuning>& tunings,
                                 const std::string& start_label) {
  std::string out;
  for (const JointTuning& t : tunings) {
    out += "- " + t.joint + " (" + TuneMethodName(t.method) + ", " + ControllerTypeName(t.type) +
           "): ";
    switch (t.method) {
      case TuneMethod::kZnStep:
        out += std::string(t.curve.kind == ProcessKind::kIntegrating ? "integrating"
                                                                     : "self-regulating") +
               " response to a " + Short(t.curve.step) + " step, L = " + Short(t.curve.delay) +
               " s, R = " + Short(t.curve.normalized_slope) + " /s per unit input";
        if (t.curve.kind == ProcessKind::kSelfRegulating) {
          out += ", T = " + Short(t.curve.time_constant) + " s, K = " + Short(t.curve.gain);
        }
        out += ", inner damping " + Short(t.inner_damping);
        break;
      case TuneMethod::kZnUltimate:
        out += "Ku = " + Short(t.ultimate.ku) + ", Tu = " + Short(t.ultimate.tu) + " s (" +
               Short(t.ultimate.period_in_samples) + " samples), " +
               std::to_string(t.ultimate.trials.size()) + " experiments, actuator lag " +
               Short(t.actuator_lag) + " s, inner damping " + Short(t.inner_damping);
        break;
      case TuneMethod::kRefine:
        out += std::to_string(t.refine.rounds.size()) + " rounds, targets " +
               (t.refine.met ? "met" : "not all met");
        break;
    }
    if (t.method != TuneMethod::kRefine) {
      out += "; Kp = " + Short(t.standard.kp) + ", Ti = " + Short(t.standard.ti) +
             " s, Td = " + Short(t.standard.td) + " s";
    }
    out += t.tuned_stable ? "; tuned loop stable" : "; tuned loop NOT stable/settled";
    out += "\n";
  }
  out +=
      "\n| joint | gains | p | i | d | i_clamp | rise time s | overshoot % | settling time s "
      "(5 %) | static error |\n";
  out += "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  for (const JointTuning& t : tunings) {
    out += "| " + t.joint + " | " + start_label + " | " + GainCells(t.start) + " | " +
           MetricsCells(t.start_metrics) + " |\n";
    out += "| " + t.joint + " | " + TuneMethodName(t.method) + " " + ControllerTypeName(t.type) +
           " | " + GainCells(t.tuned) + " | " + MetricsCells(t.tuned_metrics) + " |\n";
  }
  return out;
}

}  // namespace armenv::tune
