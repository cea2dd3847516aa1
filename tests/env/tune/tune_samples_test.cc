// Tuning over drawn arms (samples.h): the sampled plant's record is its worst sample's, the
// summary's worst is at least its median, the draws are reproducible from the seed and differ
// between arms, and refining on the worst case does not make the worst case worse.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "env/sim/env_config.h"
#include "env/tune/arm_plant.h"
#include "env/tune/refine.h"
#include "env/tune/samples.h"

namespace armenv::tune {
namespace {

// drawn arms per experiment: enough to spread, few enough to keep the test at a second or two
constexpr int kSamples = 5;
constexpr double kStep = 0.3;    // rad
constexpr double kRecord = 1.5;  // s
const std::string kTestArm = std::string(ARMENV_SOURCE_DIR) + "/tests/testdata/env_arm5.xml";
const char* kJoint = "joint2";

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

sim::EnvConfig DrawnConfig() {
  return sim::ParseEnvConfigYaml(R"(randomize:
  mass: {scale: {uniform: [0.8, 1.2]}}
  damping: {scale: {uniform: [0.5, 1.5]}}
)");
}

SampledArmPlant Plant(uint64_t seed) {
  ArmPlantOptions o;
  o.settle_time = 0.3;
  return SampledArmPlant(Read(kTestArm), kTestArm, StartingControllers(kTestArm, ""), DrawnConfig(),
                         kJoint, o, kSamples, seed, RefineTargets{});
}

TEST(TuneSamples, TheRecordIsTheWorstSampleAndDrawsAreReproducible) {
  SampledArmPlant plant = Plant(7);
  const LoopGains start =
      ToLoopGains(StartingControllers(kTestArm, "").position_controllers[1].pid);
  const Response worst = plant.ClosedLoopStep(start, kStep, kRecord);
  ASSERT_EQ(static_cast<int>(plant.last_metrics().size()), kSamples);
  const double worst_cost = TargetViolation(ClosedLoopMetrics(worst), RefineTargets{});
  double most = 0;
  bool differ = false;
  for (const StepMetrics& m : plant.last_metrics()) {
    most = std::max(most, TargetViolation(m, RefineTargets{}));
    differ |= m.final_value != plant.last_metrics()[0].final_value;
  }
  EXPECT_EQ(worst_cost, most);
  EXPECT_TRUE(differ) << "the drawn arms should respond differently";
  const SampleSummary s = plant.Evaluate(start, kStep, kRecord);
  EXPECT_EQ(s.samples, kSamples);
  for (const SampleFigure* f : {&s.rise_time, &s.overshoot, &s.settling_time, &s.static_error}) {
    EXPECT_GE(f->worst, f->median);
  }
  // the same seed draws the same arms, another seed others
  SampledArmPlant again = Plant(7), other = Plant(100);  // arms 100.. share none with 7..11
  const SampleSummary s2 = again.Evaluate(start, kStep, kRecord);
  EXPECT_EQ(s2.static_error.worst, s.static_error.worst);
  EXPECT_EQ(s2.overshoot.median, s.overshoot.median);
  EXPECT_NE(other.Evaluate(start, kStep, kRecord).static_error.worst, s.static_error.worst);
  // a config without draws is refused
  EXPECT_THROW(SampledArmPlant(Read(kTestArm), kTestArm, StartingControllers(kTestArm, ""), {},
                               kJoint, {}, kSamples, 0, RefineTargets{}),
               std::invalid_argument);
}

TEST(TuneSamples, RefiningTheWorstCaseDoesNotWorsenIt) {
  SampledArmPlant plant = Plant(3);
  const LoopGains start =
      ToLoopGains(StartingControllers(kTestArm, "").position_controllers[1].pid);
  RefineOptions ro;
  ro.amplitude = kStep;
  ro.duration = kRecord;
  ro.max_rounds = 8;
  ro.i_clamp = 0;  // keep the start's clamp
  const double before = plant.Evaluate(start, kStep, kRecord).worst_violation;
  const RefineResult r = RefineGains(plant, start, RefineTargets{}, ro);
  const double after = plant.Evaluate(r.gains, kStep, kRecord).worst_violation;
  EXPECT_LE(after, before);
  EXPECT_GT(r.rounds.size(), 1u);
}

}  // namespace
}  // namespace armenv::tune
