// Pool benchmarks (docs/protocol.md, "Pool over many servers"), in one run so the ratios compare.
// Every server runs Server::Run on a thread of its own with its own LCM socket, one batch thread
// each (as `armenv serve --threads 1`), so servers use the cores as separate processes would:
//   PairedRatios/N         N envs: direct, pool over one, pool over two, interleaved per iteration:
//                          medians of the ratios (and each server's mean round trip)
//   DirectClient           Client::StepBatch of 16 envs on one server
//   PoolSync/S             Pool::Step of 16 envs over S servers (16/S envs each)
//   PoolAsync/S            Pool Send/Recv of 16 envs over S servers, batch size 8 (the learner
//                          sends each received half straight back)
// Ratios: PoolSync/2 / PoolSync/1 env steps/s (target >= 1.7 on 2 cores), PoolSync/1 /
// DirectClient (target >= 0.95), PoolAsync/S / PoolSync/S (reported; async cannot be
// interleaved with sync per iteration: its servers would go on working while sync is timed).
// Needs udpm (threads do not share memq://): run inside a network namespace with
// ARMENV_BENCH_URL=udpm://239.255.76.67:7667?ttl=0 (docs/protocol.md gives the command).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "env/net/client.h"
#include "env/net/pool.h"
#include "env/net/server.h"
#include "env/net/sim_backend.h"
#include "tests/bench/net_bench_common.h"

namespace {

using namespace armenv;
using bench::Arm;
using bench::Median;
using bench::Url;

constexpr int kEnvs = 16;
constexpr int kBatch = kEnvs / 2;

// `count` servers of `envs` each, named benchN, each serving on its own thread and socket
class Servers {
 public:
  Servers(int count, int envs) {
    static int sets = 0;
    const std::string prefix = "bench" + std::to_string(sets++) + "_";
    for (int s = 0; s < count; ++s) {
      auto h = std::make_unique<Hosted>();
      h->backend = std::make_unique<net::SimBackend>(Arm(), envs, 1);
      h->lcm = std::make_unique<net::LcmTransport>(Url());
      net::ServerOptions o;
      o.name = prefix + std::to_string(s);
      o.announce_period = 0;
      h->server = std::make_unique<net::Server>(h->backend.get(), h->lcm.get(), o);
      names_.push_back(o.name);
      hosted_.push_back(std::move(h));
    }
    for (auto& h : hosted_) {
      net::Server* server = h->server.get();
      h->thread = std::thread([this, server] { server->Run(stop_); });
    }
  }
  ~Servers() {
    stop_.store(true);
    for (auto& h : hosted_) h->thread.join();
  }
  const std::vector<std::string>& names() const { return names_; }

 private:
  struct Hosted {
    std::unique_ptr<net::SimBackend> backend;
    std::unique_ptr<net::LcmTransport> lcm;
    std::unique_ptr<net::Server> server;
    std::thread thread;
  };
  std::atomic<bool> stop_{false};
  std::vector<std::unique_ptr<Hosted>> hosted_;
  std::vector<std::string> names_;
};

bool NeedsUdpm(benchmark::State& state) {
  if (Url().rfind("udpm://", 0) == 0) return true;
  state.SkipWithError("needs ARMENV_BENCH_URL=udpm://... (inside a network namespace)");
  return false;
}

net::PoolOptions Options(const Servers& servers, int batch, int envs = kEnvs) {
  net::PoolOptions o;
  o.num_envs = envs;
  o.servers = servers.names();
  o.discover_ms = 0;
  o.timeout_ms = 1000;
  o.max_attempts = 5;
  o.heartbeat_timeout_s = 0;
  o.batch_size = batch;
  return o;
}

std::vector<int32_t> AllIds(int envs = kEnvs) {
  std::vector<int32_t> ids(envs);
  for (int i = 0; i < envs; ++i) ids[i] = i;
  return ids;
}

void DirectClient(benchmark::State& state) {
  if (!NeedsUdpm(state)) return;
  Servers servers(1, kEnvs);
  net::LcmTransport lcm(Url());
  net::Client client(&lcm, net::ClientOptions{servers.names()[0], 1000, 5});
  const std::vector<int32_t> ids = AllIds();
  client.ResetBatch(ids);
  const std::vector<std::vector<double>> actions(kEnvs, std::vector<double>(Arm()->nu(), 0.0));
  for (auto _ : state) benchmark::DoNotOptimize(client.StepBatch(ids, net::kModeTorque, actions));
  state.SetItemsProcessed(state.iterations() * kEnvs);
}

void PoolSync(benchmark::State& state) {
  if (!NeedsUdpm(state)) return;
  const int count = static_cast<int>(state.range(0));
  Servers servers(count, kEnvs / count);
  net::LcmTransport lcm(Url());
  net::Pool pool(&lcm, Options(servers, 0));
  pool.ResetAll(1);
  const std::vector<int32_t> ids = AllIds();
  const std::vector<std::vector<double>> actions(kEnvs, std::vector<double>(Arm()->nu(), 0.0));
  for (auto _ : state) benchmark::DoNotOptimize(pool.Step(ids, net::kModeTorque, actions));
  state.SetItemsProcessed(state.iterations() * kEnvs);
}

void PoolAsync(benchmark::State& state) {
  if (!NeedsUdpm(state)) return;
  const int count = static_cast<int>(state.range(0));
  Servers servers(count, kEnvs / count);
  net::LcmTransport lcm(Url());
  net::Pool pool(&lcm, Options(servers, kBatch));
  pool.ResetAll(1);
  const std::vector<std::vector<double>> actions(kBatch, std::vector<double>(Arm()->nu(), 0.0));
  pool.Send(AllIds(), net::kModeTorque,
            std::vector<std::vector<double>>(kEnvs, std::vector<double>(Arm()->nu(), 0.0)));
  // one iteration: receive a batch of 8 and send it straight back
  for (auto _ : state) {
    const net::PoolBatch b = pool.Recv();
    pool.Send(b.reply.env_ids, net::kModeTorque, actions);
  }
  while (pool.in_flight() > 0) pool.Recv();
  state.SetItemsProcessed(state.iterations() * kBatch);
}

// the three set-ups side by side, interleaved in every iteration (the same machine state for
// all on a shared, noisy machine): the direct client and a pool over one server (both on that
// server), and a pool over two other servers; counters are medians of per-iteration ratios of
// env steps/s (pool1_vs_direct: target >= 0.95; pool2_vs_pool1: target >= 1.7 on 2 idle cores)
void PairedRatios(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  if (!NeedsUdpm(state)) return;
  const int envs = static_cast<int>(state.range(0));
  Servers one(1, envs);
  net::LcmTransport lcm_direct(Url()), lcm_one(Url()), lcm_two(Url());
  net::Client client(&lcm_direct, net::ClientOptions{one.names()[0], 1000, 5});
  net::Pool pool_one(&lcm_one, Options(one, 0, envs));
  Servers two(2, envs / 2);
  // the second set's names must differ from the first's
  net::Pool pool_two(&lcm_two, Options(two, 0, envs));
  const std::vector<int32_t> ids = AllIds(envs);
  client.ResetBatch(ids);
  pool_one.ResetAll(1);
  pool_two.ResetAll(1);
  const std::vector<std::vector<double>> actions(envs, std::vector<double>(Arm()->nu(), 0.0));
  std::vector<double> pool_vs_direct, two_vs_one, direct_us, one_us, two_us;
  auto us = [](Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); };
  for (auto _ : state) {
    const auto t0 = Clock::now();
    benchmark::DoNotOptimize(client.StepBatch(ids, net::kModeTorque, actions));
    const auto t1 = Clock::now();
    benchmark::DoNotOptimize(pool_one.Step(ids, net::kModeTorque, actions));
    const auto t2 = Clock::now();
    benchmark::DoNotOptimize(pool_two.Step(ids, net::kModeTorque, actions));
    const auto t3 = Clock::now();
    direct_us.push_back(us(t1 - t0));
    one_us.push_back(us(t2 - t1));
    two_us.push_back(us(t3 - t2));
    pool_vs_direct.push_back(direct_us.back() / one_us.back());
    two_vs_one.push_back(one_us.back() / two_us.back());
  }
  state.counters["direct_us"] = Median(direct_us);
  state.counters["pool1_us"] = Median(one_us);
  state.counters["pool2_us"] = Median(two_us);
  state.counters["pool1_vs_direct"] = Median(pool_vs_direct);
  state.counters["pool2_vs_pool1"] = Median(two_vs_one);
  // mean round trip of each server's requests (s0 of the pool over two finishes first or not)
  for (int s = 0; s < 2; ++s) {
    const net::PoolServer& srv = pool_two.servers()[s];
    state.counters["pool2_s" + std::to_string(s) + "_rtt_us"] =
        srv.requests ? 1e6 * srv.round_trip_s / srv.requests : 0.0;
  }
  state.SetItemsProcessed(state.iterations() * envs * 3);
}

BENCHMARK(PairedRatios)->Arg(16)->Arg(64)->UseRealTime();
BENCHMARK(DirectClient)->UseRealTime();
BENCHMARK(PoolSync)->Arg(1)->Arg(2)->UseRealTime();
BENCHMARK(PoolAsync)->Arg(1)->Arg(2)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
