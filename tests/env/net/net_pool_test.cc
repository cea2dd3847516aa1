// The pool over several in-process servers on one memq:// transport (SimBackend on the paper
// arm, reach task, short episodes so runs cross autoresets): placement by capacity, the same
// observations bit for bit over one, two or three servers and through the direct client, async
// send/recv equal to sync, failover (a silent server, a restarted one) with exactly-once counts
// on the survivors, and bad input.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <random>
#include <thread>

#include "env/net/client.h"
#include "env/net/pool.h"
#include "env/net/server.h"
#include "env/net/sim_backend.h"
#include "env/sim/env.h"

namespace armenv::net {
namespace {

constexpr int kEnvs = 6;
constexpr int kSteps = 40;  // crosses at least one autoreset (episodes of 15 steps)
constexpr int kEpisodeSteps = 15;
constexpr uint64_t kSeed = 1234;
constexpr int kPatientMs = 5000;

std::shared_ptr<const sim::ArmModel> Arm() {
  static auto arm = [] {
    sim::EnvConfig config;
    config.task.name = "reach";
    config.max_episode_steps = kEpisodeSteps;
    return sim::ArmModel::Load(std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.xml", "",
                               config);
  }();
  return arm;
}

// servers with the given capacities, named s0, s1, ... on one memq transport
struct Bus {
  explicit Bus(const std::vector<int>& capacities) {
    for (size_t i = 0; i < capacities.size(); ++i) Add("s" + std::to_string(i), capacities[i]);
  }
  void Add(const std::string& name, int envs) {
    backends.push_back(std::make_unique<SimBackend>(Arm(), envs));
    ServerOptions o;
    o.name = name;
    servers.push_back(std::make_unique<Server>(backends.back().get(), &lcm, o));
  }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& s : servers) out.push_back(s->name());
    return out;
  }
  LcmTransport lcm{"memq://"};
  std::vector<std::unique_ptr<SimBackend>> backends;
  std::vector<std::unique_ptr<Server>> servers;
};

PoolOptions Options(const std::vector<std::string>& names, int envs = kEnvs) {
  PoolOptions o;
  o.num_envs = envs;
  o.servers = names;
  o.discover_ms = 0;
  o.timeout_ms = kPatientMs;
  o.max_attempts = 3;
  return o;
}

// env k's torque at step t: a fixed function of (k, t) inside the bounds
std::vector<double> Action(int k, int t, const ServedSpec& spec) {
  const ModeSpec& m = *spec.FindMode(kModeTorque);
  std::mt19937_64 rng(static_cast<uint64_t>(k) * 1000003 + t);
  std::vector<double> a(m.size());
  for (int j = 0; j < m.size(); ++j) {
    std::uniform_real_distribution<double> u(m.low[j], m.high[j]);
    a[j] = 0.2 * u(rng);
  }
  return a;
}

std::vector<std::vector<double>> Actions(const std::vector<int32_t>& ids, int t,
                                         const ServedSpec& spec) {
  std::vector<std::vector<double>> out;
  for (int32_t k : ids) out.push_back(Action(k, t, spec));
  return out;
}

std::vector<int32_t> AllIds(int n) {
  std::vector<int32_t> ids(n);
  for (int k = 0; k < n; ++k) ids[k] = k;
  return ids;
}

// (capacities) => every env's observations over the run, [step][env]
std::vector<std::vector<std::vector<double>>> PoolRun(const std::vector<int>& capacities) {
  Bus bus(capacities);
  Pool pool(&bus.lcm, Options(bus.names()));
  std::vector<std::vector<std::vector<double>>> out;
  out.push_back(pool.ResetAll(kSeed).reply.observation);
  for (int t = 0; t < kSteps; ++t) {
    out.push_back(pool.Step(kModeTorque, Actions(AllIds(kEnvs), t, pool.spec())).reply.observation);
  }
  return out;
}

TEST(NetPool, SeedRuleIsDeriveEnvSeed) {
  for (uint64_t s : {0ULL, 7ULL, ~0ULL}) {
    for (uint64_t k : {0ULL, 1ULL, 63ULL}) EXPECT_EQ(PoolEnvSeed(s, k), sim::DeriveEnvSeed(s, k));
  }
  // moved envs draw seeds of their own
  EXPECT_NE(MovedEnvSeed(kSeed, 0, 1), MovedEnvSeed(kSeed, 1, 1));
  EXPECT_NE(MovedEnvSeed(kSeed, 0, 1), MovedEnvSeed(kSeed, 0, 2));
}

TEST(NetPool, PlacesByCapacity) {
  Bus bus({8, 4, 4});
  Pool pool(&bus.lcm, Options(bus.names(), 8));
  ASSERT_EQ(pool.servers().size(), 3u);
  EXPECT_EQ(pool.servers()[0].envs, 4);
  EXPECT_EQ(pool.servers()[1].envs, 2);
  EXPECT_EQ(pool.servers()[2].envs, 2);
  // contiguous blocks, each on its server's env ids from 0
  for (int k = 0; k < 8; ++k) {
    const Placement& p = pool.placement()[k];
    EXPECT_EQ(p.server, k < 4 ? 0 : k < 6 ? 1 : 2) << k;
    EXPECT_EQ(p.env, k < 4 ? k : k < 6 ? k - 4 : k - 6) << k;
  }
  EXPECT_EQ(pool.spec().num_envs, 8);
}

TEST(NetPool, SameObservationsOverOneTwoThreeServersAndTheDirectClient) {
  const auto one = PoolRun({kEnvs});
  const auto two = PoolRun({3, 3});
  const auto three = PoolRun({4, 1, 1});
  ASSERT_EQ(one.size(), static_cast<size_t>(kSteps + 1));
  EXPECT_EQ(one, two);
  EXPECT_EQ(one, three);
  // the direct client over one server with the same per-env seeds
  Bus bus({kEnvs});
  Client client(&bus.lcm, ClientOptions{"s0", kPatientMs, 3});
  std::vector<int64_t> seeds;
  for (int k = 0; k < kEnvs; ++k)
    seeds.push_back(static_cast<int64_t>(sim::DeriveEnvSeed(kSeed, k)));
  EXPECT_EQ(client.ResetBatch(AllIds(kEnvs), seeds).observation, one[0]);
  int autoresets = 0;
  for (int t = 0; t < kSteps; ++t) {
    const auto r =
        client.StepBatch(AllIds(kEnvs), kModeTorque, Actions(AllIds(kEnvs), t, client.Spec()));
    EXPECT_EQ(r.observation, one[t + 1]) << "step " << t;
    for (int8_t s : r.step_type) autoresets += s == kStepFirst;
  }
  EXPECT_GT(autoresets, 0);
}

TEST(NetPool, AsyncSendRecvMatchesSync) {
  const auto sync = PoolRun({3, 3});
  Bus bus({3, 3});
  PoolOptions o = Options(bus.names());
  o.batch_size = kEnvs / 2;
  Pool pool(&bus.lcm, o);
  ASSERT_EQ(pool.ResetAll(kSeed).reply.observation, sync[0]);
  // each env's step count; results compared per env with the synchronous run
  std::vector<int> t(kEnvs, 0);
  pool.Send(AllIds(kEnvs), kModeTorque, Actions(AllIds(kEnvs), 0, pool.spec()));
  int received = 0;
  while (received < kEnvs * kSteps) {
    const PoolBatch b = pool.Recv();
    ASSERT_EQ(b.reply.num_envs, kEnvs / 2);
    std::vector<int32_t> again;
    for (int i = 0; i < b.reply.num_envs; ++i) {
      const int32_t k = b.reply.env_ids[i];
      ++t[k];
      ++received;
      EXPECT_EQ(b.reply.observation[i], sync[t[k]][k]) << "env " << k << " step " << t[k];
      EXPECT_EQ(b.lost[i], "");
      if (t[k] < kSteps) again.push_back(k);
    }
    std::vector<std::vector<double>> actions;
    for (int32_t k : again) actions.push_back(Action(k, t[k], pool.spec()));
    if (!again.empty()) pool.Send(again, kModeTorque, actions);
  }
  EXPECT_EQ(pool.in_flight(), 0);
  // an env in flight cannot be sent again
  pool.Send({0}, kModeTorque, {Action(0, 0, pool.spec())});
  EXPECT_THROW(pool.Send({0}, kModeTorque, {Action(0, 0, pool.spec())}), std::invalid_argument);
  EXPECT_EQ(pool.Recv().reply.env_ids, std::vector<int32_t>{0});
}

// a server that stops answering loses its envs to the others; the survivors' steps stay
// exactly once (their own counters equal the pool's)
TEST(NetPool, FailoverMovesTheEnvsOfASilentServer) {
  Bus bus({4, 4});
  PoolOptions o = Options(bus.names(), 4);
  o.timeout_ms = 20;
  o.max_attempts = 3;
  Pool pool(&bus.lcm, o);
  ASSERT_EQ(pool.servers()[0].envs, 2);
  pool.ResetAll(kSeed);
  for (int t = 0; t < 3; ++t) pool.Step(kModeTorque, Actions(AllIds(4), t, pool.spec()));
  const auto before = pool.Step(kModeTorque, Actions(AllIds(4), 3, pool.spec()));
  // server s1 (envs 2, 3) goes silent
  bus.servers[1].reset();
  const PoolBatch cut = pool.Step(kModeTorque, Actions(AllIds(4), 4, pool.spec()));
  EXPECT_FALSE(pool.servers()[1].alive);
  EXPECT_NE(pool.servers()[1].lost_reason.find("no reply from server 's1'"), std::string::npos)
      << pool.servers()[1].lost_reason;
  // it answered before: no talk of keys
  EXPECT_EQ(pool.servers()[1].lost_reason.find("key"), std::string::npos)
      << pool.servers()[1].lost_reason;
  for (int k = 0; k < 4; ++k) {
    if (k < 2) {
      EXPECT_EQ(cut.lost[k], "");
      EXPECT_EQ(cut.reply.truncated[k], 0);
    } else {
      EXPECT_NE(cut.lost[k], "");
      EXPECT_EQ(cut.reply.truncated[k], 1);
      EXPECT_EQ(cut.reply.terminated[k], 0);
      EXPECT_EQ(cut.reply.step_type[k], kStepLast);
      EXPECT_EQ(cut.reply.observation[k], before.reply.observation[k]);  // the last one seen
      EXPECT_EQ(pool.placement()[k].server, 0);
      EXPECT_EQ(pool.placement()[k].moves, 1);
    }
  }
  EXPECT_EQ(pool.servers()[0].envs, 4);
  // the moved envs' next step is their new episode's start, without acting
  const PoolBatch first = pool.Step(kModeTorque, Actions(AllIds(4), 5, pool.spec()));
  EXPECT_EQ(first.reply.step_type[2], kStepFirst);
  EXPECT_EQ(first.reply.step_type[3], kStepFirst);
  EXPECT_EQ(first.reply.episode_step[2], 0);
  for (int t = 6; t < 10; ++t) {
    const PoolBatch b = pool.Step(kModeTorque, Actions(AllIds(4), t, pool.spec()));
    for (int k = 0; k < 4; ++k) EXPECT_EQ(b.lost[k], "");
  }
  // exactly once on the survivor: what it counted is what the pool asked of it
  const auto status = pool.ServerStatus(0);
  EXPECT_EQ(status.env_steps, pool.servers()[0].env_steps);
  EXPECT_EQ(status.env_resets, pool.servers()[0].env_resets);
  // 2 envs x 10 steps, 2 moved envs x 4 acting steps (steps 6..9)
  EXPECT_EQ(status.env_steps, 2 * 10 + 2 * 4);
  EXPECT_EQ(status.env_resets, 2 + 2);
}

// heartbeats: a pause of the learner (heartbeats queued meanwhile) drops nobody; a server whose
// heartbeat stops is dropped with that reason
TEST(NetPool, HeartbeatLossDropsAServerAPauseDoesNot) {
  Bus bus({2, 2});
  auto tick = [&](int s, double t) { bus.servers[s]->Tick(t); };
  tick(0, 0.0);
  tick(1, 0.0);
  PoolOptions o = Options(bus.names(), 2);
  o.discover_ms = 200;  // hears both heartbeats
  o.heartbeat_timeout_s = 0.15;
  Pool pool(&bus.lcm, o);
  pool.ResetAll(kSeed);
  // the learner pauses 0.3 s; both servers announce meanwhile (ServerOptions' period is 1 s)
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  tick(0, 1.0);
  tick(1, 1.0);
  PoolBatch b = pool.Step(kModeTorque, Actions(AllIds(2), 0, pool.spec()));
  EXPECT_TRUE(pool.servers()[0].alive && pool.servers()[1].alive);
  EXPECT_EQ(b.lost, std::vector<std::string>(2, ""));
  // s1 stops announcing
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  tick(0, 2.0);
  b = pool.Step(kModeTorque, Actions(AllIds(2), 1, pool.spec()));
  EXPECT_TRUE(pool.servers()[0].alive);
  EXPECT_FALSE(pool.servers()[1].alive);
  EXPECT_NE(pool.servers()[1].lost_reason.find("sent no heartbeat"), std::string::npos)
      << pool.servers()[1].lost_reason;
  EXPECT_EQ(b.lost[0], "");
  EXPECT_EQ(b.reply.step_type[1], kStepLast);
  EXPECT_EQ(b.reply.truncated[1], 1);
  EXPECT_NE(b.lost[1], "");
  EXPECT_EQ(pool.placement()[1].server, 0);
}

// a server restarted under its name (a new incarnation) is not taken for the old one: its old
// envs end truncated and move; the new incarnation joins as an empty server
TEST(NetPool, RestartedServerIsANewIncarnation) {
  Bus bus({2, 2});
  Pool pool(&bus.lcm, Options(bus.names(), 4));
  pool.ResetAll(kSeed);
  pool.Step(kModeTorque, Actions(AllIds(4), 0, pool.spec()));
  const int64_t old_incarnation = pool.servers()[1].incarnation_id;
  bus.servers[1].reset();
  bus.backends[1] = std::make_unique<SimBackend>(Arm(), 2);
  ServerOptions so;
  so.name = "s1";
  bus.servers[1] = std::make_unique<Server>(bus.backends[1].get(), &bus.lcm, so);
  // its heartbeat tells the pool (Tick publishes one)
  bus.servers[1]->Tick(0.0);
  const PoolBatch b = pool.Step(kModeTorque, Actions(AllIds(4), 1, pool.spec()));
  EXPECT_FALSE(pool.servers()[1].alive);
  EXPECT_NE(b.lost[2], "");
  EXPECT_EQ(b.reply.truncated[3], 1);
  ASSERT_EQ(pool.servers().size(), 3u);
  EXPECT_EQ(pool.servers()[2].name, "s1");
  EXPECT_NE(pool.servers()[2].incarnation_id, old_incarnation);
  EXPECT_TRUE(pool.servers()[2].alive);
  EXPECT_EQ(pool.placement()[2].server, 2);
  const PoolBatch next = pool.Step(kModeTorque, Actions(AllIds(4), 2, pool.spec()));
  EXPECT_EQ(next.reply.step_type[2], kStepFirst);
  pool.Step(kModeTorque, Actions(AllIds(4), 3, pool.spec()));
  EXPECT_EQ(pool.ServerStatus(2).env_steps, 2);  // one acting step each since the move
  EXPECT_EQ(pool.ServerStatus(0).env_steps, 2 * 4);
}

TEST(NetPool, BadInputIsRefusedWithAReason) {
  Bus bus({2, 2});
  EXPECT_THROW(Pool(&bus.lcm, Options(bus.names(), 5)), std::invalid_argument);
  EXPECT_THROW(Pool(&bus.lcm, Options({"s0", "s0"}, 1)), std::invalid_argument);
  EXPECT_THROW(Pool(&bus.lcm, Options({"bad name"}, 1)), std::invalid_argument);
  Pool pool(&bus.lcm, Options(bus.names(), 4));
  EXPECT_THROW(pool.Step(kModeTorque, Actions(AllIds(4), 0, pool.spec())), std::invalid_argument);
  pool.ResetAll(kSeed);
  EXPECT_THROW(pool.Step({0, 0}, kModeTorque, Actions({0, 0}, 0, pool.spec())),
               std::invalid_argument);
  EXPECT_THROW(pool.Step({4}, kModeTorque, Actions({0}, 0, pool.spec())), std::invalid_argument);
  EXPECT_THROW(pool.Step({0}, kModeTorque, {{1.0}}), std::invalid_argument);
  // what a server would refuse is refused before any server acts
  std::vector<std::vector<double>> nan = Actions(AllIds(4), 0, pool.spec());
  nan[3][0] = std::nan("");
  EXPECT_THROW(pool.Step(kModeTorque, nan), std::invalid_argument);
  EXPECT_THROW(pool.Step(static_cast<int8_t>(99), Actions(AllIds(4), 0, pool.spec())),
               std::invalid_argument);
  EXPECT_EQ(pool.ServerStatus(0).env_steps, 0);
  EXPECT_EQ(pool.ServerStatus(1).env_steps, 0);
  EXPECT_EQ(pool.in_flight(), 0);
  EXPECT_EQ(pool.Step(kModeTorque, Actions(AllIds(4), 0, pool.spec())).reply.num_envs, 4);
}

TEST(NetPool, ObserveReturnsTheRowsAskedInOrderAndStepsNothing) {
  Bus bus({3, 3});
  Pool pool(&bus.lcm, Options(bus.names()));
  const PoolBatch first = pool.ResetAll(kSeed);
  const PoolBatch stepped = pool.Step(kModeTorque, Actions(AllIds(kEnvs), 0, pool.spec()));
  // envs of both servers, out of order: each row is that env's last observation
  const std::vector<int32_t> ids = {5, 0, 3, 1};
  const PoolBatch seen = pool.Observe(ids);
  ASSERT_EQ(seen.reply.num_envs, 4);
  EXPECT_EQ(seen.reply.kind, kKindObserve);
  EXPECT_EQ(seen.reply.env_ids, ids);
  for (size_t i = 0; i < ids.size(); ++i) {
    EXPECT_EQ(seen.reply.observation[i], stepped.reply.observation[ids[i]]) << ids[i];
    EXPECT_EQ(seen.lost[i], "");
  }
  EXPECT_EQ(pool.ServerStatus(0).env_steps + pool.ServerStatus(1).env_steps, kEnvs);
  EXPECT_THROW(pool.Observe({0, 0}), std::invalid_argument);
  EXPECT_THROW(pool.Observe({kEnvs}), std::invalid_argument);
  // no camera on these servers: the server's refusal, as from the direct client
  EXPECT_THROW(pool.Image(0), RequestError);
  (void)first;
}

TEST(NetPool, BatchSizeAndSeedCanBeSetBetweenCalls) {
  Bus bus({kEnvs});
  Pool pool(&bus.lcm, Options(bus.names()));
  EXPECT_EQ(pool.batch_size(), kEnvs);
  pool.set_batch_size(2);
  EXPECT_EQ(pool.batch_size(), 2);
  EXPECT_THROW(pool.set_batch_size(kEnvs + 1), std::invalid_argument);
  pool.set_seed(99);
  EXPECT_EQ(pool.seed(), 99u);
  pool.ResetAll(kSeed);
  EXPECT_EQ(pool.seed(), kSeed);
  pool.Send(AllIds(kEnvs), kModeTorque, Actions(AllIds(kEnvs), 0, pool.spec()));
  EXPECT_THROW(pool.set_batch_size(3), std::logic_error);
  for (int k = 0; k < kEnvs / 2; ++k) EXPECT_EQ(pool.Recv().reply.num_envs, 2);
  EXPECT_EQ(pool.in_flight(), 0);
  pool.set_batch_size(0);
  EXPECT_EQ(pool.batch_size(), kEnvs);
}

TEST(NetPool, DifferentEnvsDoNotPool) {
  LcmTransport lcm{"memq://"};
  sim::EnvConfig config;
  config.task.name = "none";
  config.max_episode_steps = kEpisodeSteps;
  SimBackend a(Arm(), 1);
  SimBackend b(sim::ArmModel::Load(std::string(ARMENV_SOURCE_DIR) + "/mjcf/models/paper_arm5.xml",
                                   "", config),
               1);
  Server sa(&a, &lcm, ServerOptions{"reach"});
  Server sb(&b, &lcm, ServerOptions{"none"});
  try {
    Pool pool(&lcm, Options({"reach", "none"}, 2));
    ADD_FAILURE() << "pooled two different envs";
  } catch (const std::invalid_argument& e) {
    // it says what differs, entry by entry of the spec documents
    EXPECT_NE(std::string(e.what()).find("serves another env than server 'reach': task: none vs "
                                         "reach"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace armenv::net
