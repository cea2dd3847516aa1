// Tuning that holds over drawn arms (`armenv tune --randomize FILE --samples N`): one joint's
// closed-loop step run on N arms drawn by the env config's `randomize:` section (env/sim
// randomize.h), sample i being the env reset with DeriveEnvSeed(seed, i), so the arms are the
// ones `armenv rollout --seed` would draw.
//
// SampledArmPlant is a LoopPlant whose closed-loop step runs every sample and returns the
// record of the worst one (the largest TargetViolation against the refinement's targets; a
// diverged or unrisen record is worst): the refinement on it improves the worst case. Its
// open-loop step is the nominal arm's (the ZN methods tune the nominal arm). The per-sample
// metrics of the last closed-loop step give the worst and median figures per joint.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "env/tune/arm_plant.h"
#include "env/tune/refine.h"
#include "env/tune/step_metrics.h"

namespace armenv::tune {

// one metric over the samples
struct SampleFigure {
  double median = 0;
  double worst = 0;  // the largest (static error: the largest magnitude)
};

struct SampleSummary {
  int samples = 0;
  int not_settled = 0;  // records that end outside the band, diverged or gave no metrics
  SampleFigure rise_time, overshoot, settling_time, static_error;
  double worst_violation = 0;  // TargetViolation of the worst sample
};

// the most drawn arms a plant takes: every closed-loop step of the tuning runs each of them
// (about 10 ms of simulation a sample here), so this bounds one step to seconds, not hours
inline constexpr int kMaxSamples = 1000;

class SampledArmPlant : public LoopPlant {
 public:
  // (MJCF text and name, controllers, env config with its randomize section, joint, options,
  //  samples in 1..kMaxSamples, base seed, the targets that rank the samples) => plant. Throws
  // std::invalid_argument for samples out of range or a config without randomisation, and what
  // ArmPlant throws.
  SampledArmPlant(std::string mjcf_xml, std::string mjcf_name, ControllersConfig controllers,
                  const sim::EnvConfig& config, const std::string& joint,
                  const ArmPlantOptions& options, int samples, uint64_t seed,
                  RefineTargets targets);

  std::string Name() const override { return nominal_->Name(); }
  double SampleTime() const override { return nominal_->SampleTime(); }
  double OperatingPoint() const override { return nominal_->OperatingPoint(); }
  double EffortLimit() const override { return nominal_->EffortLimit(); }
  double HoldEffort() const override { return nominal_->HoldEffort(); }
  Response OpenLoopStep(double du, double duration) override {
    return nominal_->OpenLoopStep(du, duration);
  }
  // every sample's step; the worst record is returned
  Response ClosedLoopStep(const LoopGains& gains, double amplitude, double duration) override;

  // the metrics of every sample of the last closed-loop step (samples)
  const std::vector<StepMetrics>& last_metrics() const { return last_; }
  // (gains, amplitude, duration) => the summary over the samples
  SampleSummary Evaluate(const LoopGains& gains, double amplitude, double duration);

 private:
  std::unique_ptr<ArmPlant> nominal_;  // the arm without draws
  std::unique_ptr<ArmPlant> drawn_;    // the arm with the config's draws
  int samples_ = 1;
  uint64_t seed_ = 0;
  RefineTargets targets_;
  std::vector<StepMetrics> last_;
};

// (summaries of the start and tuned gains per joint, joints, start label) => a Markdown table:
// per joint two rows with median / worst of rise time, overshoot, settling time, static error
[[nodiscard]] std::string SampleReportMarkdown(const std::vector<std::string>& joints,
                                               const std::vector<SampleSummary>& start,
                                               const std::vector<SampleSummary>& tuned,
                                               const std::string& start_label,
                                               const std::string& tuned_label);

}  // namespace armenv::tune
