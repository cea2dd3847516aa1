// Server discovery (env/net/discovery.h): the first valid heartbeat wins, a wanted name is waited
// for, malformed, misnamed or unsigned heartbeats are ignored, the wait ends empty-handed when
// nobody announces, no subscription is left behind; and a real Server is found over memq://.
#include "env/net/discovery.h"

#include <gtest/gtest.h>
#include <armenv_msgs/announce_t.hpp>

#include <chrono>
#include <deque>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "env/net/protocol.h"
#include "env/net/server.h"
#include "env/net/wire.h"
#include "tests/env/net/net_toy_backend.h"

namespace armenv::net {
namespace {

// a wait long enough for any heartbeat already queued
constexpr int kWaitMs = 2000;
// a wait that must run out
constexpr int kShortWaitMs = 150;

// a transport whose Handle delivers the messages published so far, one per call, in order
class QueueTransport : public Transport {
 public:
  int Publish(const std::string& channel, const uint8_t* data, int size) override {
    queue_.emplace_back(channel, std::vector<uint8_t>(data, data + size));
    return 0;
  }
  int Subscribe(const std::string& channel, Handler handler) override {
    handlers_[next_] = {channel, std::move(handler)};
    return next_++;
  }
  void Unsubscribe(int token) override { handlers_.erase(token); }
  int Handle(int timeout_ms) override {
    ++handles_;
    if (queue_.empty()) return 0;
    const auto message = std::move(queue_.front());
    queue_.pop_front();
    for (auto& [token, h] : handlers_) {
      if (h.first == message.first) {
        h.second(message.first, message.second.data(), static_cast<int>(message.second.size()));
      }
    }
    return 1;
  }
  size_t subscriptions() const { return handlers_.size(); }
  int handles() const { return handles_; }

 private:
  std::deque<std::pair<std::string, std::vector<uint8_t>>> queue_;
  std::map<int, std::pair<std::string, Handler>> handlers_;
  int next_ = 1;
  int handles_ = 0;
};

const AuthKey kNoKey;
const AuthKey kKey(std::string("0123456789abcdef-discovery-key"));

// (server name, key) => a heartbeat's bytes, signed with the key
std::vector<uint8_t> Heartbeat(const std::string& name, const AuthKey& key = kNoKey) {
  armenv_msgs::announce_t a{};
  a.server_name = name;
  a.channel_prefix = "ARMENV/" + name + "/";
  a.protocol_version = kProtocolVersion;
  a.num_envs = 1;
  a.incarnation_id = 7;
  std::vector<uint8_t> bytes(a.getEncodedSize());
  a.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  key.Sign(&bytes);
  return bytes;
}

void Announce(Transport* t, const std::vector<uint8_t>& bytes) {
  t->Publish(kAnnounceChannel, bytes.data(), static_cast<int>(bytes.size()));
}

TEST(Discovery, TheFirstValidHeartbeatWins) {
  QueueTransport t;
  const std::vector<uint8_t> good = Heartbeat("alpha");
  Announce(&t, std::vector<uint8_t>(good.begin(), good.begin() + 5));     // truncated
  Announce(&t, Heartbeat("no spaces allowed"));                           // not a server name
  t.Publish("ARMENV_OTHER", good.data(), static_cast<int>(good.size()));  // another channel
  Announce(&t, good);
  Announce(&t, Heartbeat("beta"));
  EXPECT_EQ(DiscoverServer(&t, kWaitMs, kNoKey), "alpha");
  EXPECT_EQ(t.subscriptions(), 0u);
}

TEST(Discovery, AWantedNameIsWaitedFor) {
  QueueTransport t;
  Announce(&t, Heartbeat("alpha"));
  Announce(&t, Heartbeat("beta"));
  Announce(&t, Heartbeat("gamma"));
  EXPECT_EQ(DiscoverServer(&t, kWaitMs, kNoKey, "gamma"), "gamma");
  EXPECT_EQ(DiscoverServer(&t, kShortWaitMs, kNoKey, "delta"), "");
  EXPECT_EQ(t.subscriptions(), 0u);
}

TEST(Discovery, WithAKeyOnlySignedHeartbeatsCount) {
  QueueTransport t;
  Announce(&t, Heartbeat("unsigned"));
  Announce(&t, Heartbeat("forged", AuthKey(std::string("another-key-of-16-bytes+"))));
  Announce(&t, Heartbeat("signed", kKey));
  EXPECT_EQ(DiscoverServer(&t, kWaitMs, kKey), "signed");
  // without a key a signed heartbeat (its trailer) still names a server (issue 29: a client
  // without the key then learns from its timeout that the server may require one, instead of
  // hearing of no server at all); other trailing bytes stay malformed
  std::vector<uint8_t> padded = Heartbeat("padded");
  padded.resize(padded.size() + kAuthTagBytes - 1, 0);
  Announce(&t, padded);
  Announce(&t, Heartbeat("signed", kKey));
  EXPECT_EQ(DiscoverServer(&t, kWaitMs, kNoKey), "signed");
}

TEST(Discovery, NobodyAnnouncesTheWaitRunsOut) {
  QueueTransport t;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(DiscoverServer(&t, kShortWaitMs, kNoKey), "");
  const double waited_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(waited_ms, kShortWaitMs);
  EXPECT_GT(t.handles(), 0);
  EXPECT_EQ(t.subscriptions(), 0u);
}

TEST(Discovery, FindsARealServer) {
  LcmTransport lcm{"memq://"};
  testing::ToyBackend backend(1, 2);
  ServerOptions options{"found-me"};
  options.announce_period = 1.0;
  Server server(&backend, &lcm, options);
  server.Tick(100.0);  // the first heartbeat goes out at once
  EXPECT_EQ(DiscoverServer(&lcm, kWaitMs, kNoKey), "found-me");
}

}  // namespace
}  // namespace armenv::net
