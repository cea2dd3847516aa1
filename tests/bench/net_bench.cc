// LCM protocol benchmarks, in one run so the ratios are comparable (docs/protocol.md):
//   RawPingPong/N      raw LCM round trip of a step-request-sized message and its reply
//   InProcessStep/N    Batch::Step of N envs in process (the physics)
//   ProtocolStep/N     Client::Step of N envs through the server (SimBackend) over LCM
//   PairedOverhead     one env, the three above interleaved in every iteration (same machine
//                      state for all three); counters give the medians and the median of the
//                      per-iteration overhead
// One env: overhead = ProtocolStep/1 - RawPingPong/1 - InProcessStep/1 (target <= 15 us);
// PairedOverhead's `overhead_us` is the figure to quote on a shared, noisy machine.
// 64 envs: throughput ratio = InProcessStep/64 time / ProtocolStep/64 time (target >= 0.8).
// 16 envs: ProtocolStep/16 items/s, the `armenv serve` figure compared across models (pruned or
// not, via ARMENV_BENCH_MODEL) in docs/performance.md.
// The URL is $ARMENV_BENCH_URL (default memq://; udpm inside a network namespace).
#include <benchmark/benchmark.h>
#include <lcm/lcm.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

#include "env/net/client.h"
#include "env/net/server.h"
#include "env/net/sim_backend.h"
#include "env/net/wire.h"
#include "tests/bench/net_bench_common.h"

namespace {

using namespace armenv;
using bench::Arm;
using bench::Median;
using bench::Url;

// a raw LCM ping of an n-env step request's size answered by a pong of its reply's size, on
// one transport (which the protocol may share)
class PingPong {
 public:
  PingPong(net::Transport* lcm, const sim::ArmModel& arm, int n)
      : lcm_(lcm),
        ping_(8 + 24 + 9 + n * (4 + 8 * arm.nu()), 1),
        pong_(8 + 24 + 2 + 5 + 8 + n * (8 * arm.observation_spec().size + 28), 2) {
    lcm_->Subscribe("BENCH_PING", [this](const std::string&, const uint8_t*, int) {
      lcm_->Publish("BENCH_PONG", pong_.data(), static_cast<int>(pong_.size()));
    });
    lcm_->Subscribe("BENCH_PONG", [this](const std::string&, const uint8_t*, int) { got_ = true; });
  }
  // one round trip
  void Run() {
    got_ = false;
    lcm_->Publish("BENCH_PING", ping_.data(), static_cast<int>(ping_.size()));
    while (!got_) lcm_->Handle(100);
  }

 private:
  net::Transport* lcm_;
  std::vector<uint8_t> ping_, pong_;
  bool got_ = false;
};

void RawPingPong(benchmark::State& state) {
  net::LcmTransport lcm(Url());
  PingPong ping_pong(&lcm, *Arm(), static_cast<int>(state.range(0)));
  for (auto _ : state) ping_pong.Run();
}

void InProcessStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  sim::Batch batch(Arm(), n);
  batch.ResetAll(1);
  std::vector<int> ids(n);
  for (int i = 0; i < n; ++i) ids[i] = i;
  std::vector<double> actions(n * Arm()->nu(), 0.0);
  std::vector<sim::StepResult> results(n);
  std::vector<double> obs(n * Arm()->observation_spec().size);
  for (auto _ : state) {
    batch.Step(ids.data(), n, sim::ActionMode::kTorque, actions.data(),
               static_cast<int>(actions.size()), results.data(), obs.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}

void ProtocolStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  net::SimBackend backend(Arm(), n);
  net::LcmTransport lcm(Url());
  net::Server server(&backend, &lcm, net::ServerOptions{"bench"});
  net::Client client(&lcm, net::ClientOptions{"bench", 1000, 5});
  std::vector<int32_t> ids(n);
  for (int i = 0; i < n; ++i) ids[i] = i;
  client.Reset(ids);
  std::vector<std::vector<double>> actions(n, std::vector<double>(Arm()->nu(), 0.0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(client.Step(ids, net::kModeTorque, actions));
  }
  state.SetItemsProcessed(state.iterations() * n);
}

void PairedOverhead(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  auto arm = Arm();
  net::LcmTransport lcm(Url());
  // the raw ping-pong on the same LCM instance as the server and client
  PingPong ping_pong(&lcm, *arm, 1);
  // the in-process env
  sim::Batch batch(arm, 1);
  batch.ResetAll(1);
  const int id = 0;
  std::vector<double> action(arm->nu(), 0.0);
  sim::StepResult result;
  std::vector<double> obs(arm->observation_spec().size);
  // the protocol
  net::SimBackend backend(arm, 1);
  net::Server server(&backend, &lcm, net::ServerOptions{"bench"});
  net::Client client(&lcm, net::ClientOptions{"bench", 1000, 5});
  const std::vector<int32_t> ids{0};
  client.Reset(ids);
  const std::vector<std::vector<double>> actions(1, action);
  std::vector<double> pingpong, physics, protocol, overhead;
  auto us = [](Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); };
  for (auto _ : state) {
    const auto t0 = Clock::now();
    ping_pong.Run();
    const auto t1 = Clock::now();
    batch.Step(&id, 1, sim::ActionMode::kTorque, action.data(), arm->nu(), &result, obs.data());
    const auto t2 = Clock::now();
    benchmark::DoNotOptimize(client.Step(ids, net::kModeTorque, actions));
    const auto t3 = Clock::now();
    pingpong.push_back(us(t1 - t0));
    physics.push_back(us(t2 - t1));
    protocol.push_back(us(t3 - t2));
    overhead.push_back(protocol.back() - pingpong.back() - physics.back());
  }
  state.counters["pingpong_us"] = Median(pingpong);
  state.counters["physics_us"] = Median(physics);
  state.counters["protocol_us"] = Median(protocol);
  state.counters["overhead_us"] = Median(overhead);
}

BENCHMARK(RawPingPong)->Arg(1)->Arg(64)->UseRealTime();
BENCHMARK(InProcessStep)->Arg(1)->Arg(8)->Arg(16)->Arg(64)->UseRealTime();
BENCHMARK(ProtocolStep)->Arg(1)->Arg(8)->Arg(16)->Arg(64)->UseRealTime();
BENCHMARK(PairedOverhead)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
