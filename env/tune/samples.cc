#include "env/tune/samples.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "base/io/text_io.h"
#include "env/sim/env.h"

namespace armenv::tune {
namespace {

// (values) => their median (the mean of the middle two for an even count)
double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

SampleFigure Figure(const std::vector<double>& v) {
  SampleFigure f;
  f.median = Median(v);
  f.worst = v.empty() ? 0 : *std::max_element(v.begin(), v.end());
  return f;
}

std::string Cell(double v, int digits = 3) {
  if (!std::isfinite(v)) return "—";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

}  // namespace

SampledArmPlant::SampledArmPlant(std::string mjcf_xml, std::string mjcf_name,
                                 ControllersConfig controllers, const sim::EnvConfig& config,
                                 const std::string& joint, const ArmPlantOptions& options,
                                 int samples, uint64_t seed, RefineTargets targets)
    : samples_(samples), seed_(seed), targets_(targets) {
  if (samples < 1 || samples > kMaxSamples) {
    throw std::invalid_argument("samples: expected 1.." + std::to_string(kMaxSamples) + ", got " +
                                std::to_string(samples));
  }
  if (config.randomize.empty()) {
    throw std::invalid_argument("samples: the env config randomises nothing");
  }
  sim::EnvConfig nominal = config;
  nominal.randomize = sim::RandomizeConfig{};
  nominal_ = std::make_unique<ArmPlant>(mjcf_xml, mjcf_name, controllers, nominal, joint, options);
  drawn_ = std::make_unique<ArmPlant>(std::move(mjcf_xml), std::move(mjcf_name),
                                      std::move(controllers), config, joint, options);
}

Response SampledArmPlant::ClosedLoopStep(const LoopGains& gains, double amplitude,
                                         double duration) {
  last_.clear();
  Response worst;
  double worst_cost = -1;
  for (int i = 0; i < samples_; ++i) {
    drawn_->set_reset_seed(sim::DeriveEnvSeed(seed_, i));
    Response r = drawn_->ClosedLoopStep(gains, amplitude, duration);
    const StepMetrics m = ClosedLoopMetrics(r);
    double cost =
        r.diverged ? std::numeric_limits<double>::infinity() : TargetViolation(m, targets_);
    if (std::isnan(cost)) cost = std::numeric_limits<double>::infinity();
    last_.push_back(m);
    if (cost > worst_cost) {
      worst_cost = cost;
      worst = std::move(r);
    }
  }
  return worst;
}

SampleSummary SampledArmPlant::Evaluate(const LoopGains& gains, double amplitude, double duration) {
  const Response worst = ClosedLoopStep(gains, amplitude, duration);
  SampleSummary s;
  s.samples = static_cast<int>(last_.size());
  std::vector<double> rise, overshoot, settling, error;
  for (const StepMetrics& m : last_) {
    if (!m.valid || !m.settled) ++s.not_settled;
    const double inf = std::numeric_limits<double>::infinity();
    rise.push_back(m.valid && m.rose ? m.rise_time : inf);
    overshoot.push_back(m.valid ? 100 * m.overshoot : inf);
    settling.push_back(m.valid && m.settled ? m.settling_time : inf);
    error.push_back(m.valid ? std::abs(m.static_error) : inf);
  }
  s.rise_time = Figure(rise);
  s.overshoot = Figure(overshoot);
  s.settling_time = Figure(settling);
  s.static_error = Figure(error);
  s.worst_violation = worst.diverged ? std::numeric_limits<double>::infinity()
                                     : TargetViolation(ClosedLoopMetrics(worst), targets_);
  return s;
}

std::string SampleReportMarkdown(const std::vector<std::string>& joints,
                                 const std::vector<SampleSummary>& start,
                                 const std::vector<SampleSummary>& tuned,
                                 const std::string& start_label, const std::string& tuned_label) {
  std::string out =
      "| joint | gains | samples | not settled | rise s median / worst | overshoot % median / "
      "worst | settling s median / worst | abs static error rad median / worst |\n"
      "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  auto row = [&](const std::string& joint, const std::string& label, const SampleSummary& s) {
    auto pair = [](const SampleFigure& f, int digits) {
      return Cell(f.median, digits) + " / " + Cell(f.worst, digits);
    };
    out += "| " + joint + " | " + label + " | " + std::to_string(s.samples) + " | " +
           std::to_string(s.not_settled) + " | " + pair(s.rise_time, 3) + " | " +
           pair(s.overshoot, 3) + " | " + pair(s.settling_time, 3) + " | " +
           pair(s.static_error, 2) + " |\n";
  };
  for (size_t k = 0; k < joints.size(); ++k) {
    if (k < start.size()) row("`" + joints[k] + "`", start_label, start[k]);
    if (k < tuned.size()) row("", tuned_label, tuned[k]);
  }
  return out;
}

}  // namespace armenv::tune
