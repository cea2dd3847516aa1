// The cost of randomisation (docs/env.md "Randomisation"): a reset and a step of the paper arm's
// env without draws, with draws that leave MuJoCo's derived constants alone (damping, gains,
// actuators), and with mass / CoM draws (the private model's mj_setConst). Run by hand:
//   build/bin/sim_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <string>

#include "env/sim/env.h"

namespace {

using armenv::sim::ActionMode;
using armenv::sim::ArmModel;
using armenv::sim::Env;
using armenv::sim::EnvConfig;
using armenv::sim::ParseEnvConfigYaml;

const std::string kArm = std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.xml";
const std::string kGains =
    std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5_controllers.yaml";

// 0: no section, 1: joint and actuator draws, 2: also masses and centres of mass
EnvConfig Config(int kind) {
  std::string yaml = "task: {kind: reach}\n";
  if (kind >= 1) {
    yaml +=
        "randomize:\n  damping: {scale: {uniform: [0.5, 1.5]}}\n"
        "  pid_p: {scale: {uniform: [0.9, 1.1]}}\n"
        "  actuator_lag: {value: {uniform: [0.001, 0.02]}}\n";
  }
  if (kind >= 2) {
    yaml +=
        "  mass: {scale: {uniform: [0.8, 1.2]}}\n"
        "  com: {offset: {normal: [0, 0.01]}}\n";
  }
  return ParseEnvConfigYaml(yaml);
}

void BM_Reset(benchmark::State& state) {
  Env env(ArmModel::Load(kArm, kGains, Config(static_cast<int>(state.range(0)))));
  uint64_t seed = 0;
  for (auto _ : state) env.Reset(++seed);
  // the env's model: the shared one, or its private copy (bytes of one mjModel)
  state.counters["private_model_bytes"] =
      env.mj() == env.model().mj() ? 0.0 : static_cast<double>(mj_sizeModel(env.mj()));
}
BENCHMARK(BM_Reset)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

void BM_Step(benchmark::State& state) {
  Env env(ArmModel::Load(kArm, kGains, Config(static_cast<int>(state.range(0)))));
  env.Reset(1);
  std::vector<double> target(env.action_size(), 0.1);
  armenv::sim::StepResult r;
  for (auto _ : state) {
    env.Step(ActionMode::kPosition, target.data(), env.action_size(), &r);
    if (r.step_type == armenv::sim::StepType::kLast) env.Reset(2);
  }
}
BENCHMARK(BM_Step)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
