// Exactly-once, sessions, authentication, reply validation and identity under hostile peers
// (issue 13, "Protocol and trust"), in one process over memq:// on the toy backend. Each test
// reproduces a defect of the fault campaign and checks that it is gone. The freshness tests
// (issue 29, "Trust boundaries, round two") replay captured signed requests and heartbeats.
#include <gtest/gtest.h>
#include <armenv_msgs/announce_t.hpp>
#include <armenv_msgs/observe_request_t.hpp>
#include <armenv_msgs/reset_request_t.hpp>
#include <armenv_msgs/spec_request_t.hpp>
#include <armenv_msgs/status_reply_t.hpp>
#include <armenv_msgs/step_request_t.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <thread>

#include "env/net/auth.h"
#include "env/net/client.h"
#include "env/net/pool.h"
#include "env/net/server.h"
#include "env/net/wire.h"
#include "tests/env/net/net_toy_backend.h"

namespace armenv::net {
namespace {

using armenv::net::testing::ToyBackend;
using Msg = armenv_msgs::batch_reply_t;
constexpr int8_t kPosition = kModePosition;
// a timeout no scheduling hiccup reaches (nothing is lost in these tests)
constexpr int kPatientMs = 5000;
// the issue's flood: fresh client ids inside one retry window with --max-clients 8
constexpr int kFloodClients = 84;
constexpr int kSmallCache = 8;
constexpr double kHorizon = 60;

void Pump(Transport* t) {
  for (int k = 0; k < 100000 && t->Handle(0) > 0; ++k) {
  }
}

struct Capture {
  Capture(Transport* t, const std::string& channel) {
    t->Subscribe(channel, [this](const std::string&, const uint8_t* d, int n) {
      messages.emplace_back(d, d + n);
    });
  }
  std::vector<std::vector<uint8_t>> messages;
  Msg LastBatch(int trailer = 0) const {
    Msg m;
    EXPECT_FALSE(messages.empty());
    if (messages.empty()) return m;
    const auto& b = messages.back();
    EXPECT_EQ(SafeDecode(BatchReplySchema(), b.data(), b.size() - trailer, &m), WireError::kNone);
    return m;
  }
};

std::vector<uint8_t> StepRequest(int64_t client_id, int64_t request_id, std::vector<int32_t> ids,
                                 std::vector<std::vector<double>> a, int64_t incarnation = 0) {
  armenv_msgs::step_request_t m{};
  m.utime = NowMicros();
  m.client_id = client_id;
  m.request_id = request_id;
  m.mode = kPosition;
  m.num_envs = static_cast<int32_t>(ids.size());
  m.action_dim = a.empty() ? 0 : static_cast<int32_t>(a[0].size());
  m.env_ids = std::move(ids);
  m.actions = std::move(a);
  m.incarnation_id = incarnation;
  return Encode(m);
}

std::vector<uint8_t> ResetRequest(int64_t client_id, int64_t request_id, std::vector<int32_t> ids,
                                  std::vector<std::string> names = {},
                                  std::vector<double> values = {}) {
  armenv_msgs::reset_request_t m{};
  m.utime = NowMicros();
  m.client_id = client_id;
  m.request_id = request_id;
  m.num_envs = static_cast<int32_t>(ids.size());
  m.env_ids = std::move(ids);
  m.num_options = static_cast<int32_t>(names.size());
  m.option_names = std::move(names);
  m.option_values = std::move(values);
  return Encode(m);
}

std::vector<uint8_t> ObserveRequest(int64_t client_id, int64_t request_id,
                                    std::vector<int32_t> ids) {
  armenv_msgs::observe_request_t m{};
  m.utime = NowMicros();
  m.client_id = client_id;
  m.request_id = request_id;
  m.num_envs = static_cast<int32_t>(ids.size());
  m.env_ids = std::move(ids);
  return Encode(m);
}

void Send(Transport* t, const std::string& channel, const std::vector<uint8_t>& bytes) {
  t->Publish(channel, bytes.data(), static_cast<int>(bytes.size()));
  Pump(t);
}

// --- item 1: exactly-once whatever other peers send ------------------------------------------

TEST(NetTrust, CachePressureNeverMakesARetryActTwice) {
  LcmTransport lcm{"memq://"};
  ToyBackend backend(1, 2);
  double now = 1000;
  ServerOptions options{"pressure"};
  options.max_clients = kSmallCache;
  options.retry_horizon_s = kHorizon;
  options.clock = [&] { return now; };
  Server server(&backend, &lcm, options);
  const Channels& ch = server.channels();
  Capture replies(&lcm, ch.reply);
  constexpr int64_t kVictim = 5;
  Send(&lcm, ch.reset, ResetRequest(kVictim, 1, {0}));
  const std::vector<uint8_t> step = StepRequest(kVictim, 2, {0}, {{1, 1}});
  Send(&lcm, ch.step, step);
  ASSERT_EQ(backend.steps(0), 1);

  // a flood of fresh client ids inside the victim's retry window
  for (int k = 0; k < kFloodClients; ++k) {
    now += 0.01;
    Send(&lcm, ch.observe, ObserveRequest(1000 + k, 1, {0}));
  }
  EXPECT_EQ(server.num_clients(), kSmallCache);
  EXPECT_EQ(server.counters().sessions_refused, kFloodClients - (kSmallCache - 1));
  EXPECT_EQ(replies.LastBatch().status, kStatusResourceExhausted);
  EXPECT_EQ(server.counters().evictions, 0);

  // the victim's retry is answered from its session, not acted again
  Send(&lcm, ch.step, step);
  EXPECT_EQ(replies.LastBatch().status, kStatusOk);
  EXPECT_EQ(backend.steps(0), 1);

  // beyond the horizon idle sessions go (the victim's too), but a very late repeat of its step
  // meets the tombstone and is refused instead of acting again
  now += kHorizon + 1;
  for (int k = 0; k < kSmallCache; ++k) Send(&lcm, ch.observe, ObserveRequest(5000 + k, 1, {0}));
  EXPECT_EQ(server.counters().evictions, kSmallCache);
  now += kHorizon + 1;
  Send(&lcm, ch.step, step);
  EXPECT_EQ(replies.LastBatch().status, kStatusAborted);
  EXPECT_EQ(backend.steps(0), 1);
  // the victim's next request continues its session
  Send(&lcm, ch.step, StepRequest(kVictim, 3, {0}, {{1, 1}}));
  EXPECT_EQ(replies.LastBatch().status, kStatusOk);
  EXPECT_EQ(backend.steps(0), 2);
}

TEST(NetTrust, ReadOnlyRequestsMakeNoSession) {
  LcmTransport lcm{"memq://"};
  ToyBackend backend(1, 2);
  Server server(&backend, &lcm, ServerOptions{"readonly"});
  for (int k = 0; k < 2000; ++k) {
    armenv_msgs::spec_request_t r{};
    r.client_id = 10 + k;
    r.request_id = 1;
    r.protocol_version = kProtocolVersion;
    lcm.Publish(server.channels().spec_request, Encode(r).data(), r.getEncodedSize());
  }
  Pump(&lcm);
  EXPECT_EQ(server.counters().replies, 2000);
  EXPECT_EQ(server.num_clients(), 0);
}

// --- item 2: sessions one peer cannot lock out ------------------------------------------------

TEST(NetTrust, SpoofedInt64MaxRequestIdDoesNotLockOutTheClient) {
  LcmTransport lcm{"memq://"};
  ToyBackend backend(2, 2);
  Server server(&backend, &lcm, ServerOptions{"spoofed"});
  Client client(&lcm, ClientOptions{"spoofed", kPatientMs, 3});
  client.Reset({0});
  client.Step({0}, kPosition, {{1, 1}});
  const int64_t victim = client.client_id();
  // the victim's client_id is on the bus: another peer sends INT64_MAX with it
  Send(&lcm, server.channels().observe, ObserveRequest(victim, INT64_MAX, {1}));
  Msg r = client.Step({0}, kPosition, {{1, 1}});
  EXPECT_EQ(r.status, kStatusOk);
  EXPECT_EQ(backend.steps(0), 2);
  EXPECT_EQ(client.stats().rekeys, 1);
  EXPECT_NE(client.client_id(), victim);
}

TEST(NetTrust, ClientRestartedWithTheSameIdIsNotLockedOut) {
  LcmTransport lcm{"memq://"};
  ToyBackend backend(1, 2);
  Server server(&backend, &lcm, ServerOptions{"restart"});
  for (int run = 0; run < 3; ++run) {
    Client client(&lcm, ClientOptions{"restart", kPatientMs, 3, 777});
    if (run == 0) client.Reset({0});
    EXPECT_EQ(client.Step({0}, kPosition, {{1, 1}}).status, kStatusOk);
    EXPECT_EQ(client.stats().rekeys, 0);
    EXPECT_EQ(client.client_id(), 777);
  }
  EXPECT_EQ(backend.steps(0), 3);
  EXPECT_EQ(server.counters().stale, 0);
}

TEST(NetTrust, AnyFirstRequestIdWorks) {
  LcmTransport lcm{"memq://"};
  ToyBackend backend(1, 2);
  Server server(&backend, &lcm, ServerOptions{"firstid"});
  Capture replies(&lcm, server.channels().reply);
  for (int64_t id : {INT64_MIN, int64_t{0}, int64_t{-5}, INT64_MAX}) {
    SCOPED_TRACE(id);
    Send(&lcm, server.channels().observe, ObserveRequest(900 + (id & 0xff), id, {0}));
    EXPECT_EQ(replies.LastBatch().status, kStatusOk) << replies.LastBatch().message;
  }
}

// --- item 2: the shared key -------------------------------------------------------------------

TEST(NetTrust, AuthKeyDropsAndCountsEveryUnsignedRequest) {
  LcmTransport lcm{"memq://"};
  ToyBackend backend(1, 2);
  const AuthKey key(std::string(32, 'k'));
  ServerOptions options{"secure"};
  options.auth = key;
  Server server(&backend, &lcm, options);
  Capture replies(&lcm, server.channels().reply);

  ClientOptions signed_options{"secure", kPatientMs, 3};
  signed_options.auth = key;
  Client good(&lcm, signed_options);
  good.Reset({0});
  EXPECT_EQ(good.Step({0}, kPosition, {{1, 1}}).status, kStatusOk);
  ASSERT_FALSE(replies.messages.empty());
  EXPECT_TRUE(
      key.Verify(replies.messages.back().data(), static_cast<int>(replies.messages.back().size())));
  EXPECT_EQ(replies.LastBatch(kAuthTagBytes).status, kStatusOk);

  // no key, a wrong key, a forged trailer: dropped and counted, nothing acts
  // the client says why a keyed server may stay silent
  Client plain(&lcm, ClientOptions{"secure", 5, 2});
  try {
    plain.Spec();
    ADD_FAILURE() << "an unsigned request was answered";
  } catch (const TimeoutError& e) {
    EXPECT_NE(std::string(e.what()).find("may require a key"), std::string::npos) << e.what();
  }
  ClientOptions wrong_options{"secure", 5, 2};
  wrong_options.auth = AuthKey(std::string(32, 'x'));
  Client wrong(&lcm, wrong_options);
  try {
    wrong.Spec();
    ADD_FAILURE() << "a request signed with another key was answered";
  } catch (const TimeoutError& e) {
    EXPECT_NE(std::string(e.what()).find("may require another key"), std::string::npos) << e.what();
  }
  std::vector<uint8_t> forged = StepRequest(good.client_id(), INT64_MAX, {0}, {{2, 2}});
  forged.resize(forged.size() + kAuthTagBytes, 0xab);
  Send(&lcm, server.channels().step, forged);
  EXPECT_EQ(server.counters().unauthenticated, 5);
  EXPECT_EQ(backend.steps(0), 1);
  EXPECT_EQ(good.Status().unauthenticated, 5);
  // the signed client goes on
  EXPECT_EQ(good.Step({0}, kPosition, {{1, 1}}).status, kStatusOk);
  EXPECT_EQ(backend.steps(0), 2);
}

TEST(NetTrust, AuthKeyFiles) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("armenv_key_" + std::to_string(RandomClientId() & 0xffff));
  std::filesystem::create_directories(dir);
  const std::string good = (dir / "good").string(), short_key = (dir / "short").string();
  std::ofstream(good) << "0123456789abcdef0123\n";
  std::ofstream(short_key) << "abc\n";
  const AuthKey from_file = AuthKey::FromFile(good);
  std::vector<uint8_t> message = {1, 2, 3};
  from_file.Sign(&message);
  // the final newline is not part of the key
  EXPECT_TRUE(AuthKey("0123456789abcdef0123").Verify(message.data(), message.size()));
  EXPECT_THROW(AuthKey::FromFile(short_key), std::invalid_argument);
  EXPECT_THROW(AuthKey::FromFile(dir.string()), std::invalid_argument);
  EXPECT_THROW(AuthKey::FromFile((dir / "missing").string()), std::invalid_argument);
  // a key file others may read is used, with a warning naming it (as ssh warns)
  namespace fs = std::filesystem;
  fs::permissions(good, fs::perms::owner_read | fs::perms::owner_write);
  std::vector<std::string> warnings;
  AuthKey::FromFile(good, &warnings);
  EXPECT_TRUE(warnings.empty());
  fs::permissions(good, fs::perms::others_read, fs::perm_options::add);
  AuthKey::FromFile(good, &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("'" + good + "' is accessible by others"), std::string::npos)
      << warnings[0];
  EXPECT_NE(warnings[0].find("chmod 600"), std::string::npos) << warnings[0];
  std::filesystem::remove_all(dir);
}

// --- issue 29: freshness of signed messages ---------------------------------------------------

// (request, utime) => its encoding with that utime, signed with `key`
template <typename Msg>
std::vector<uint8_t> SignedAt(Msg m, int64_t utime_us, const AuthKey& key) {
  m.utime = utime_us;
  std::vector<uint8_t> bytes = Encode(m);
  key.Sign(&bytes);
  return bytes;
}

armenv_msgs::observe_request_t Observe(int64_t client_id, int64_t request_id) {
  armenv_msgs::observe_request_t m{};
  m.client_id = client_id;
  m.request_id = request_id;
  m.num_envs = 1;
  m.env_ids = {0};
  return m;
}

TEST(NetTrust, AReplayedSignedRequestOfAnEvictedSessionNeverActsAgain) {
  // the issue's set-up: one cache entry, no retry horizon, so every newcomer evicts
  LcmTransport lcm{"memq://"};
  ToyBackend backend(1, 2);
  const AuthKey key(std::string(32, 'k'));
  double now = 1000;
  int64_t wall_us = NowMicros();
  ServerOptions options{"evicted"};
  options.auth = key;
  options.max_clients = 1;
  options.retry_horizon_s = 0;
  options.clock = [&] { return now; };
  options.wall_clock_us = [&] { return wall_us; };
  Server server(&backend, &lcm, options);
  const Channels& ch = server.channels();
  Capture resets(&lcm, ch.reset), steps(&lcm, ch.step), replies(&lcm, ch.reply);
  ClientOptions keyed{"evicted", kPatientMs, 3};
  keyed.auth = key;
  {
    Client victim(&lcm, keyed);
    victim.Reset({0});
    for (int k = 0; k < 5; ++k) victim.Step({0}, kPosition, {{1, 1}});
  }
  ASSERT_EQ(resets.messages.size(), 1u);
  ASSERT_EQ(steps.messages.size(), 5u);
  ASSERT_EQ(server.counters().env_steps, 5);

  // far more newcomers than tombstones (16 per cache entry): the victim's session cannot be
  // forgotten inside the window, so once no tombstone can be made the newcomers are refused
  constexpr int kNewcomers = 40;
  for (int k = 0; k < kNewcomers; ++k) {
    now += 1;
    Send(&lcm, ch.observe, SignedAt(Observe(7000 + k, 1), NowMicros(), key));
  }
  EXPECT_GT(server.counters().evictions, 0);
  EXPECT_GT(server.counters().sessions_refused, 0);
  const int64_t resets_before = server.counters().env_resets;

  // the captured reset and steps, replayed: nothing acts (copies: the captures hear replays)
  const std::vector<std::vector<uint8_t>> recorded_resets = resets.messages;
  const std::vector<std::vector<uint8_t>> recorded_steps = steps.messages;
  auto replay = [&] {
    for (const auto& m : recorded_resets) {
      now += 1;
      Send(&lcm, ch.reset, m);
    }
    for (const auto& m : recorded_steps) {
      now += 1;
      Send(&lcm, ch.step, m);
    }
  };
  replay();
  EXPECT_EQ(server.counters().env_steps, 5);
  EXPECT_EQ(server.counters().env_resets, resets_before);
  EXPECT_EQ(backend.steps(0), 5);

  // past the window the victim's session may go, and a replay is refused by its date alone
  wall_us += static_cast<int64_t>((key.window_s() + 1) * 1e6);
  now += 1;
  const int64_t evictions_before = server.counters().evictions;
  Send(&lcm, ch.observe, SignedAt(Observe(9000, 1), wall_us, key));
  EXPECT_EQ(replies.LastBatch(kAuthTagBytes).status, kStatusOk);
  EXPECT_EQ(server.counters().evictions, evictions_before + 1);
  const int64_t expired_before = server.counters().expired;
  replay();
  EXPECT_EQ(server.counters().expired - expired_before, 6);
  const Msg refused = replies.LastBatch(kAuthTagBytes);
  EXPECT_EQ(refused.status, kStatusFailedPrecondition);
  EXPECT_NE(refused.message.find("outside the key's window"), std::string::npos) << refused.message;
  EXPECT_EQ(server.counters().env_steps, 5);
  EXPECT_EQ(server.counters().env_resets, resets_before);
}

TEST(NetTrust, ASignedRequestDatedOutsideTheWindowChangesNothing) {
  LcmTransport lcm{"memq://"};
  ToyBackend backend(1, 2);
  AuthKey key(std::string(32, 'k'));
  key.set_window_s(2);
  ServerOptions options{"skewed"};
  options.auth = key;
  Server server(&backend, &lcm, options);
  Capture replies(&lcm, server.channels().reply);
  // a sender whose clock is 3 s ahead, then 3 s behind, then on time
  for (double off_s : {3.0, -3.0}) {
    SCOPED_TRACE(off_s);
    Send(&lcm, server.channels().observe,
         SignedAt(Observe(42, 1), NowMicros() + static_cast<int64_t>(off_s * 1e6), key));
    const Msg r = replies.LastBatch(kAuthTagBytes);
    EXPECT_EQ(r.status, kStatusFailedPrecondition);
    EXPECT_NE(r.message.find(off_s > 0 ? "dated +3" : "dated -3"), std::string::npos) << r.message;
  }
  EXPECT_EQ(server.counters().expired, 2);
  EXPECT_EQ(server.num_clients(), 0);
  Send(&lcm, server.channels().observe, SignedAt(Observe(42, 1), NowMicros(), key));
  EXPECT_EQ(replies.LastBatch(kAuthTagBytes).status, kStatusOk);
  EXPECT_THROW(key.set_window_s(0), std::invalid_argument);
  EXPECT_THROW(key.set_window_s(INFINITY), std::invalid_argument);
}

TEST(NetTrust, AReplayedHeartbeatOfAnEarlierRunStopsNoKeyedServer) {
  LcmTransport lcm{"memq://"};
  const AuthKey key(std::string(32, 'k'));
  Capture heartbeats(&lcm, kAnnounceChannel);
  ServerOptions options{"phoenix"};
  options.auth = key;
  {
    ToyBackend backend(1, 2);
    Server earlier(&backend, &lcm, options);
    earlier.Tick(100);
    earlier.Tick(130);  // up 30 s: older than any restart
    Pump(&lcm);
  }
  ASSERT_EQ(heartbeats.messages.size(), 2u);
  const std::vector<uint8_t> recorded = heartbeats.messages.back();
  auto replay = [&] {
    lcm.Publish(kAnnounceChannel, recorded.data(), static_cast<int>(recorded.size()));
    Pump(&lcm);
  };
  // restarted a moment later (its wall clock 1 s past the recording)
  options.wall_clock_us = [] { return NowMicros() + 1000000; };
  ToyBackend backend(1, 2);
  {
    // while listening before it serves
    ServerOptions listening = options;
    listening.listen_s = 5;
    Server server(&backend, &lcm, listening);
    replay();
    EXPECT_EQ(server.conflict(), "");
    EXPECT_EQ(server.counters().announces_ignored, 1);
  }
  // and while serving
  Server server(&backend, &lcm, options);
  server.Tick(500);
  replay();
  EXPECT_EQ(server.conflict(), "");
  EXPECT_EQ(server.counters().announces_ignored, 1);
  ClientOptions keyed{"phoenix", kPatientMs, 3};
  keyed.auth = key;
  Client client(&lcm, keyed);
  EXPECT_EQ(client.Reset({0}).status, kStatusOk);

  // a keyed server that really runs under the name is still heard: the younger one stops
  ToyBackend other_backend(1, 2);
  ServerOptions other_options{"phoenix"};
  other_options.auth = key;
  Server younger(&other_backend, &lcm, other_options);
  server.Tick(510);
  younger.Tick(600);
  Pump(&lcm);
  EXPECT_NE(younger.conflict().find("another server announces the name 'phoenix'"),
            std::string::npos)
      << younger.conflict();
  EXPECT_EQ(server.conflict(), "");
}

TEST(NetTrust, AKeyedPoolKeepsALiveServerOnAReplayedOrForgedHeartbeat) {
  LcmTransport lcm{"memq://"};
  const AuthKey key(std::string(32, 'k'));
  Capture heartbeats(&lcm, kAnnounceChannel);
  ServerOptions options{"steady"};
  options.auth = key;
  {
    ToyBackend backend(2, 2);
    Server earlier(&backend, &lcm, options);
    earlier.Tick(100);
    Pump(&lcm);
  }
  ASSERT_EQ(heartbeats.messages.size(), 1u);
  const std::vector<uint8_t> recorded = heartbeats.messages.back();
  ToyBackend backend(2, 2);
  Server server(&backend, &lcm, options);
  PoolOptions po;
  po.num_envs = 2;
  po.servers = {"steady"};
  po.discover_ms = 0;
  po.timeout_ms = kPatientMs;
  po.max_attempts = 3;
  po.auth = key;
  Pool pool(&lcm, po);
  pool.ResetAll(1);
  // the earlier run's signed heartbeat, and an unsigned forgery of a new incarnation
  lcm.Publish(kAnnounceChannel, recorded.data(), static_cast<int>(recorded.size()));
  armenv_msgs::announce_t forged{};
  forged.utime = NowMicros() + 1000000;
  forged.server_name = "steady";
  forged.channel_prefix = "ARMENV/steady/";
  forged.protocol_version = kProtocolVersion;
  forged.num_envs = 2;
  forged.incarnation_id = 4242;
  const std::vector<uint8_t> bytes = Encode(forged);
  lcm.Publish(kAnnounceChannel, bytes.data(), static_cast<int>(bytes.size()));
  const PoolBatch b = pool.Step(kPosition, {{1, 1}, {1, 1}});
  ASSERT_EQ(pool.servers().size(), 1u);
  EXPECT_TRUE(pool.servers()[0].alive) << pool.servers()[0].lost_reason;
  EXPECT_EQ(b.lost[0], "");
  EXPECT_EQ(b.lost[1], "");
  EXPECT_EQ(backend.steps(0), 1);
}

// --- item 3: clients check every reply --------------------------------------------------------

// A peer that answers a client's requests itself: spec requests with a real server's spec
// (`forge_spec` applied to it, then `forge_document` to its document's text), reset requests
// with `forge` applied to a reply that would be correct.
struct Forger {
  Forger(Transport* t, const ServedSpec& spec) : transport(t), spec(spec) {
    const Channels ch(spec.server_name);
    t->Subscribe(ch.spec_request, [this, ch](const std::string&, const uint8_t* d, int n) {
      armenv_msgs::spec_request_t r;
      if (SafeDecode(SpecRequestSchema(), d, n, &r) != WireError::kNone) return;
      ServedSpec f = this->spec;
      forge_spec(&f);
      armenv_msgs::spec_reply_t s{};
      s.utime = NowMicros();
      s.client_id = r.client_id;
      s.request_id = r.request_id;
      s.status = kStatusOk;
      s.protocol_version = f.protocol_version;
      s.server_name = f.server_name;
      s.spec_hash = f.spec_hash;
      s.num_envs = f.num_envs;
      s.max_envs_per_request = f.max_envs_per_request;
      s.incarnation_id = f.incarnation_id;
      s.spec = EncodeSpecDocument(f);
      forge_document(&s.spec);
      const std::vector<uint8_t> b = Encode(s);
      transport->Publish(ch.spec_reply, b.data(), static_cast<int>(b.size()));
    });
    t->Subscribe(ch.reset, [this, ch](const std::string&, const uint8_t* d, int n) {
      armenv_msgs::reset_request_t r;
      if (SafeDecode(ResetRequestSchema(), d, n, &r) != WireError::kNone) return;
      Msg m{};
      m.client_id = r.client_id;
      m.request_id = r.request_id;
      m.kind = kKindReset;
      m.status = kStatusOk;
      m.num_envs = r.num_envs;
      m.obs_dim = this->spec.obs_dim;
      m.env_ids = r.env_ids;
      m.observation.assign(r.num_envs, std::vector<double>(m.obs_dim, 0.0));
      m.reward.assign(r.num_envs, 0.0);
      m.terminated.assign(r.num_envs, 0);
      m.truncated.assign(r.num_envs, 0);
      m.diverged.assign(r.num_envs, 0);
      m.step_type.assign(r.num_envs, kStepFirst);
      m.discount.assign(r.num_envs, 1.0);
      m.episode_step.assign(r.num_envs, 0);
      m.action_clipped.assign(r.num_envs, 0);
      m.success.assign(r.num_envs, 0);
      m.incarnation_id = this->spec.incarnation_id;
      m.spec_hash = this->spec.spec_hash;
      forge(&m);
      const std::vector<uint8_t> b = Encode(m);
      transport->Publish(ch.reply, b.data(), static_cast<int>(b.size()));
    });
  }
  Transport* transport;
  ServedSpec spec;
  std::function<void(ServedSpec*)> forge_spec = [](ServedSpec*) {};
  std::function<void(std::string*)> forge_document = [](std::string*) {};
  std::function<void(Msg*)> forge = [](Msg*) {};
};

TEST(NetTrust, ClientsRejectForgedRepliesWithAProtocolError) {
  // a real server's spec, fetched on another bus
  LcmTransport real_bus{"memq://"};
  ToyBackend backend(3, 2);
  Server server(&backend, &real_bus, ServerOptions{"forged"});
  Client fetch(&real_bus, ClientOptions{"forged", kPatientMs, 3});
  LcmTransport lcm{"memq://"};
  Forger forger(&lcm, fetch.Spec());
  {
    // the untouched reply passes: the checks below are what makes the others fail
    Client client(&lcm, ClientOptions{"forged", kPatientMs, 3});
    EXPECT_EQ(client.Reset({0, 2}).num_envs, 2);
  }
  struct Case {
    const char* what;
    std::function<void(Msg*)> forge;
  };
  const std::vector<Case> cases = {
      {"OK with zero envs",
       [](Msg* m) {
         m->num_envs = 0;
         m->env_ids.clear();
         m->observation.clear();
         m->reward.clear();
         m->terminated.clear();
         m->truncated.clear();
         m->diverged.clear();
         m->step_type.clear();
         m->discount.clear();
         m->episode_step.clear();
       }},
      {"env ids swapped", [](Msg* m) { std::swap(m->env_ids[0], m->env_ids[1]); }},
      {"NaN observation", [](Msg* m) { m->observation[1][0] = std::nan(""); }},
      {"inf reward", [](Msg* m) { m->reward[0] = INFINITY; }},
      {"NaN discount", [](Msg* m) { m->discount[0] = std::nan(""); }},
      {"wrong obs_dim",
       [](Msg* m) {
         ++m->obs_dim;
         for (auto& row : m->observation) row.push_back(0);
       }},
      {"other incarnation", [](Msg* m) { m->incarnation_id ^= 1; }},
      {"other spec hash", [](Msg* m) { m->spec_hash ^= 1; }},
      {"unknown status", [](Msg* m) { m->status = 77; }},
      {"step reply to a reset", [](Msg* m) { m->kind = kKindStep; }},
      {"step type 9", [](Msg* m) { m->step_type[0] = 9; }},
      {"terminated 2", [](Msg* m) { m->terminated[1] = 2; }},
      {"success 2", [](Msg* m) { m->success[1] = 2; }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    forger.forge = c.forge;
    Client client(&lcm, ClientOptions{"forged", kPatientMs, 3});
    try {
      client.Reset({0, 2});
      ADD_FAILURE() << "accepted";
    } catch (const ProtocolError& e) {
      EXPECT_NE(std::string(e.what()).find("protocol error from server 'forged'"),
                std::string::npos)
          << e.what();
    }
  }
  // a spec that contradicts itself
  forger.forge = [](Msg*) {};
  forger.forge_spec = [](ServedSpec* s) { s->max_envs_per_request = 0; };
  Client client(&lcm, ClientOptions{"forged", kPatientMs, 3});
  EXPECT_THROW(client.Spec(), ProtocolError);
  // goals that contradict the observation (issue 26): an unknown field, fields of two sizes, a
  // goal reward without goals, an unknown reward kind, a NaN threshold
  const std::vector<std::function<void(ServedSpec*)>> goals = {
      [](ServedSpec* s) {
        s->goal_achieved_field = "qpos";
        s->goal_desired_field = "no_such_field";
      },
      [](ServedSpec* s) {
        s->goal_achieved_field = "qpos";
        s->goal_desired_field = "episode_step";
      },
      [](ServedSpec* s) { s->goal_reward = "sparse"; },
      [](ServedSpec* s) { s->goal_reward = "shaped"; },
      [](ServedSpec* s) { s->goal_threshold = std::nan(""); },
  };
  for (size_t k = 0; k < goals.size(); ++k) {
    SCOPED_TRACE("goal forgery " + std::to_string(k));
    forger.forge_spec = goals[k];
    Client forged(&lcm, ClientOptions{"forged", kPatientMs, 3});
    EXPECT_THROW(forged.Spec(), ProtocolError);
  }
  // a consistent goal passes
  forger.forge_spec = [](ServedSpec* s) {
    s->goal_achieved_field = "qpos";
    s->goal_desired_field = "qpos";
    s->goal_reward = "dense";
  };
  Client fine(&lcm, ClientOptions{"forged", kPatientMs, 3});
  EXPECT_EQ(fine.Spec().goal_reward, "dense");
}

// a forged spec document (another peer on the bus): one ProtocolError naming the entry, never a
// crash or an allocation the document's size does not bound
TEST(NetTrust, ForgedSpecDocumentsGiveOneClearError) {
  LcmTransport real_bus{"memq://"};
  ToyBackend backend(3, 2);
  Server server(&backend, &real_bus, ServerOptions{"forged"});
  Client fetch(&real_bus, ClientOptions{"forged", kPatientMs, 3});
  LcmTransport lcm{"memq://"};
  Forger forger(&lcm, fetch.Spec());
  // (document) => its modes table replaced by n rows whose bounds alias one list of m numbers:
  // 2 n m values from a few bytes
  auto alias_bomb = [](std::string* d, int n, int m) {
    const size_t from = d->find("modes:\n"), to = d->find("ee_step:");
    std::string rows = "modes:\n  - {id: 1, name: \"x\", unit: \"\", low: &a [";
    for (int k = 0; k < m; ++k) rows += k ? ",1.0" : "1.0";
    rows += "], high: *a}\n";
    for (int k = 1; k < n; ++k) rows += "  - {id: 1, name: \"x\", unit: \"\", low: *a, high: *a}\n";
    d->replace(from, to - from, rows);
  };
  struct Case {
    const char* what;
    std::function<void(std::string*)> forge;
    const char* names;  // what the error must name
  };
  const std::vector<Case> cases = {
      {"empty", [](std::string* d) { d->clear(); }, "not a map"},
      {"a list", [](std::string* d) { *d = "[1, 2, 3]"; }, "not a map"},
      {"not YAML", [](std::string* d) { *d = "task: [1, 2\nmodes: {"; }, "not YAML"},
      {"deep nesting",
       [](std::string* d) { *d = std::string(20000, '[') + std::string(20000, ']'); },
       "spec document"},
      {"a missing entry", [](std::string* d) { d->replace(d->find("task:"), 5, "tusk:"); },
       "task: missing"},
      {"a text for a number",
       [](std::string* d) {
         const size_t at = d->find("physics_timestep: ");
         d->insert(at + 18, "\"fast\" #");
       },
       "physics_timestep: is not a number"},
      {"a map for a list",
       [](std::string* d) { d->replace(d->find("joint_names: "), 13, "joint_names: {a: 1} #"); },
       "joint_names: is not a list"},
      {"an int8 out of range", [](std::string* d) { d->replace(d->find("{id: "), 5, "{id: 300"); },
       "modes[0].id"},
      {"alias bomb", [&](std::string* d) { alias_bomb(d, 600, 200); }, "more than"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    forger.forge_document = c.forge;
    Client client(&lcm, ClientOptions{"forged", kPatientMs, 3});
    try {
      client.Spec();
      ADD_FAILURE() << "accepted";
    } catch (const ProtocolError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("protocol error from server 'forged': spec reply: spec document"),
                std::string::npos)
          << what;
      EXPECT_NE(what.find(c.names), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;  // one line
    }
  }
  // entries of the wrong shape for the env: each an error naming it
  const std::vector<std::pair<const char*, std::function<void(ServedSpec*)>>> shapes = {
      {"position_lower has 1 entries", [](ServedSpec* s) { s->position_lower.pop_back(); }},
      {"mode 'torque' bound 0", [](ServedSpec* s) { s->modes[1].low[0] = std::nan(""); }},
      {"reset option 'q0' range", [](ServedSpec* s) { s->reset_options[0].low = 9; }},
      {"no action mode", [](ServedSpec* s) { s->modes.clear(); }},
      {"timesteps", [](ServedSpec* s) { s->control_timestep = 0; }},
  };
  forger.forge_document = [](std::string*) {};
  for (const auto& [names, forge] : shapes) {
    SCOPED_TRACE(names);
    forger.forge_spec = forge;
    Client client(&lcm, ClientOptions{"forged", kPatientMs, 3});
    try {
      client.Spec();
      ADD_FAILURE() << "accepted";
    } catch (const ProtocolError& e) {
      EXPECT_NE(std::string(e.what()).find(names), std::string::npos) << e.what();
    }
  }
  // entries this build does not know are kept in the document and ignored
  forger.forge_spec = [](ServedSpec*) {};
  forger.forge_document = [](std::string* d) { *d += "a_newer_entry: [1.0, 2.0]\n"; };
  Client newer(&lcm, ClientOptions{"forged", kPatientMs, 3});
  EXPECT_EQ(newer.Spec().obs_dim, backend.spec().obs_dim);
  EXPECT_NE(newer.Spec().document.find("a_newer_entry"), std::string::npos);
  // a server of another protocol: the version error, naming both
  forger.forge_document = [](std::string*) {};
  forger.forge_spec = [](ServedSpec* s) { s->protocol_version = 5; };
  Client older(&lcm, ClientOptions{"forged", kPatientMs, 3});
  try {
    older.Spec();
    ADD_FAILURE() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("speaks protocol version 5, this client 6"),
              std::string::npos)
        << e.what();
  }
}

// --- item 4: identity -------------------------------------------------------------------------

TEST(NetTrust, AClientNoticesARestartedServerAndNothingActs) {
  LcmTransport lcm{"memq://"};
  auto first_backend = std::make_unique<ToyBackend>(2, 2);
  auto first = std::make_unique<Server>(first_backend.get(), &lcm, ServerOptions{"phoenix"});
  Client client(&lcm, ClientOptions{"phoenix", kPatientMs, 3});
  client.Reset({0});
  client.Step({0}, kPosition, {{1, 1}});
  const int64_t old_incarnation = first->incarnation_id();
  first.reset();
  // the same name, another model, reset by someone else
  ToyBackend backend(2, 2, 7);
  Server second(&backend, &lcm, ServerOptions{"phoenix"});
  EXPECT_NE(second.incarnation_id(), old_incarnation);
  Client other(&lcm, ClientOptions{"phoenix", kPatientMs, 3});
  other.Reset({0});
  try {
    client.Step({0}, kPosition, {{1, 1}});
    ADD_FAILURE() << "stepped on a stale spec";
  } catch (const ProtocolError& e) {
    EXPECT_NE(std::string(e.what()).find("restarted"), std::string::npos) << e.what();
  }
  // the request named the old incarnation: the new server did nothing with it
  EXPECT_EQ(backend.steps(0), 0);
  EXPECT_EQ(second.counters().env_steps, 0);
}

TEST(NetTrust, TheYoungerOfTwoServersWithOneNameStops) {
  LcmTransport lcm{"memq://"};
  ToyBackend a(1, 2), b(1, 2);
  Server older(&a, &lcm, ServerOptions{"dup"});
  Server younger(&b, &lcm, ServerOptions{"dup"});
  older.Tick(100);
  older.Tick(105);  // up 5 s
  younger.Tick(200);
  Pump(&lcm);
  EXPECT_NE(younger.conflict().find("another server announces the name 'dup'"), std::string::npos)
      << younger.conflict();
  EXPECT_EQ(older.conflict(), "");
  // Run returns at once for the younger one (a watchdog bounds the wait if it did not)
  std::atomic<bool> stop{false};
  std::thread watchdog([&] {
    for (int k = 0; k < 100 && !stop.load(); ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    stop.store(true);
  });
  const auto t0 = std::chrono::steady_clock::now();
  younger.Run(stop);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(2));
  stop.store(true);
  watchdog.join();
}

TEST(NetTrust, AServerRefusesToStartUnderATakenName) {
  LcmTransport lcm{"memq://"};
  ToyBackend backend(1, 2);
  ServerOptions options{"taken"};
  options.listen_s = 5;  // returns as soon as the announce is heard
  Server server(&backend, &lcm, options);
  armenv_msgs::announce_t a{};
  a.server_name = "taken";
  a.channel_prefix = "ARMENV/taken/";
  a.protocol_version = kProtocolVersion;
  a.num_envs = 4;
  a.uptime_s = 7;
  a.incarnation_id = 12345;
  const std::vector<uint8_t> bytes = Encode(a);
  lcm.Publish(kAnnounceChannel, bytes.data(), static_cast<int>(bytes.size()));
  std::atomic<bool> stop{false};
  const auto t0 = std::chrono::steady_clock::now();
  server.Run(stop);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(4));
  EXPECT_NE(server.conflict().find("'taken'"), std::string::npos) << server.conflict();
  // it never took a request
  Client client(&lcm, ClientOptions{"taken", 5, 2});
  EXPECT_THROW(client.Spec(), TimeoutError);
  EXPECT_EQ(server.counters().requests, 0);
}

// --- items 5 and 7: validation before acting --------------------------------------------------

TEST(NetTrust, ResetOptionsOutsideTheirRangeOrWithNulChangeNothing) {
  LcmTransport lcm{"memq://"};
  ToyBackend backend(1, 2);
  Server server(&backend, &lcm, ServerOptions{"ranges"});
  Client client(&lcm, ClientOptions{"ranges", kPatientMs, 3});
  ASSERT_EQ(client.Spec().reset_options.size(), 1u);
  EXPECT_EQ(client.Spec().reset_options[0].low, -3);
  client.Reset({0}, {}, {{"q0", 1.5}});
  for (double v : {100.0, 1e308, -1e200}) {
    SCOPED_TRACE(v);
    try {
      client.Reset({0}, {}, {{"q0", v}});
      ADD_FAILURE() << "accepted";
    } catch (const RequestError& e) {
      EXPECT_EQ(e.status(), kStatusInvalidArgument);
      EXPECT_NE(std::string(e.what()).find("outside its range"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(backend.resets(0), 1);
  EXPECT_EQ(backend.q(0)[0], 1.5);
  // a NUL inside an option name: INVALID_ARGUMENT, and the message stays printable
  Capture replies(&lcm, server.channels().reply);
  // (lcm-gen's encoder measures strings with strlen, so the NUL goes in after encoding, as a
  // hostile peer would send it)
  std::vector<uint8_t> bytes = ResetRequest(31, 1, {0}, {"q0Zx"}, {1.0});
  // the name's Z, not the first 0x5A byte (the wall-clock utime has one for an hour at a time)
  const std::string name = "q0Zx";
  const auto z = std::search(bytes.begin(), bytes.end(), name.begin(), name.end());
  ASSERT_NE(z, bytes.end());
  z[2] = 0;
  Send(&lcm, server.channels().reset, bytes);
  const Msg r = replies.LastBatch();
  EXPECT_EQ(r.status, kStatusInvalidArgument) << r.message;
  EXPECT_NE(r.message.find("q0\\x00x"), std::string::npos) << r.message;
  EXPECT_EQ(backend.resets(0), 1);
}

// --- item 6: socket drops ---------------------------------------------------------------------

TEST(NetTrust, SocketDropsAreReadFromProcNetUdp) {
  const std::string table =
      "   sl  local_address rem_address   st tx_queue rx_queue tr tm->when retrnsmt   uid  "
      "timeout inode ref pointer drops\n"
      "  101: 00000000:1DF3 00000000:0000 07 00000000:00000000 00:00000000 00000000     0  "
      "      0 4242 2 0000000000000000 17\n"
      "  102: 00000000:1DF3 00000000:0000 07 00000000:00000000 00:00000000 00000000     0  "
      "      0 5151 2 0000000000000000 900\n"
      "  103: 0100007F:0035 00000000:0000 07 00000000:00000000 00:00000000 00000000     0  "
      "      0 4343 2 0000000000000000 5\n";
  EXPECT_EQ(ParseUdpDrops(table, {4242, 4343}, 7667), 17);  // 5151 is another process's
  EXPECT_EQ(ParseUdpDrops(table, {9999}, 7667), -1);
  EXPECT_EQ(UdpmPort("udpm://239.255.76.67:7667?ttl=0"), 7667);
  EXPECT_EQ(UdpmPort("udpm://239.255.76.67:7700"), 7700);
  EXPECT_EQ(UdpmPort("memq://"), -1);
  // memq has no socket: the status says so
  LcmTransport lcm{"memq://"};
  ToyBackend backend(1, 2);
  Server server(&backend, &lcm, ServerOptions{"nosocket"});
  Client client(&lcm, ClientOptions{"nosocket", kPatientMs, 3});
  EXPECT_EQ(client.Status().socket_drops, -1);
  EXPECT_NE(FormatCounters(server.counters(), server.socket_drops()).find("socket_drops=n/a"),
            std::string::npos);
}

}  // namespace
}  // namespace armenv::net
