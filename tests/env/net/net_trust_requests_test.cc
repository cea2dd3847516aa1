// Exactly-once whatever other peers send, sessions one peer cannot lock out, validation before
// acting, and the socket's drops (issue 13 items 1, 2, 5-7; net_trust_util.h).
#include "tests/env/net/net_trust_util.h"

namespace armenv::net::testing {
namespace {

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
}  // namespace armenv::net::testing
