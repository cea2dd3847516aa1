// The shared key (issue 13 item 2) and the freshness of signed messages (issue 29): unsigned,
// replayed and stale requests and heartbeats change nothing (net_trust_util.h).
#include "tests/env/net/net_trust_util.h"

namespace armenv::net::testing {
namespace {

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
  // the set-up: one cache entry, no retry horizon, so every newcomer evicts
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

}  // namespace
}  // namespace armenv::net::testing
