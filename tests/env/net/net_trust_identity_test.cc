// Identity (issue 13 item 4): a restarted server is noticed, and of two servers with one name
// only one runs (net_trust_util.h).
#include "tests/env/net/net_trust_util.h"

namespace armenv::net::testing {
namespace {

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

}  // namespace
}  // namespace armenv::net::testing
