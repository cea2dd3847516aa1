// Byte transports under the protocol: LCM itself (raw bytes, no generated decode), and a
// test transport that drops and duplicates messages on purpose.
//
// With LCM's memq:// provider, messages only reach subscribers of the same lcm_t, so an
// in-process server and client share one LcmTransport and one thread pumps it: a client
// waiting for its reply calls Handle(), which also runs the server's handlers.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

typedef struct _lcm_t lcm_t;
typedef struct _lcm_subscription_t lcm_subscription_t;

namespace armenv::net {

class Transport {
 public:
  // called with the channel and the raw bytes of one message (valid during the call only)
  using Handler = std::function<void(const std::string& channel, const uint8_t* data, int size)>;

  virtual ~Transport() = default;
  // (channel, bytes) => published. Returns 0 on success, < 0 when the transport refused.
  virtual int Publish(const std::string& channel, const uint8_t* data, int size) = 0;
  // (exact channel name, handler) => a subscription token for Unsubscribe
  virtual int Subscribe(const std::string& channel, Handler handler) = 0;
  virtual void Unsubscribe(int token) = 0;
  // (timeout, ms) => > 0 when one message was dispatched, 0 on timeout, < 0 on error.
  // Must not be called from inside a handler.
  virtual int Handle(int timeout_ms) = 0;
  // () => datagrams the kernel dropped on this transport's receive socket (its buffer was
  // full), -1 when the transport has no socket or the count cannot be read
  virtual int64_t SocketDrops() const { return -1; }
};

// LCM through its C API (lcm_create, lcm_publish, lcm_subscribe, lcm_handle_timeout).
class LcmTransport : public Transport {
 public:
  // url: "memq://", "udpm://239.255.76.67:7667?ttl=0", or "" for LCM_DEFAULT_URL.
  // Throws std::runtime_error naming the url when LCM cannot start.
  explicit LcmTransport(const std::string& url);
  ~LcmTransport() override;
  LcmTransport(const LcmTransport&) = delete;
  LcmTransport& operator=(const LcmTransport&) = delete;

  int Publish(const std::string& channel, const uint8_t* data, int size) override;
  int Subscribe(const std::string& channel, Handler handler) override;
  void Unsubscribe(int token) override;
  int Handle(int timeout_ms) override;
  // udpm: the drops column of /proc/self/net/udp{,6} for this process's sockets bound to the
  // URL's port (LCM keeps its socket private); -1 for other providers
  int64_t SocketDrops() const override;
  const std::string& url() const { return url_; }

 private:
  struct Subscription {
    Handler handler;
    lcm_subscription_t* lcm_sub = nullptr;
  };
  std::string url_;
  lcm_t* lcm_ = nullptr;
  int next_token_ = 1;
  std::map<int, std::unique_ptr<Subscription>> subs_;
};

// A transport in front of another that loses and repeats published messages: each Publish is
// dropped with probability `drop`, otherwise sent, and then sent again with probability
// `duplicate`. Deterministic for a seed. Only channels containing `filter` are affected.
class FaultyTransport : public Transport {
 public:
  FaultyTransport(Transport* inner, double drop, double duplicate, uint64_t seed,
                  std::string filter = "");

  int Publish(const std::string& channel, const uint8_t* data, int size) override;
  int Subscribe(const std::string& channel, Handler handler) override {
    return inner_->Subscribe(channel, std::move(handler));
  }
  void Unsubscribe(int token) override { inner_->Unsubscribe(token); }
  int Handle(int timeout_ms) override { return inner_->Handle(timeout_ms); }
  int64_t SocketDrops() const override { return inner_->SocketDrops(); }

  int64_t dropped() const { return dropped_; }
  int64_t duplicated() const { return duplicated_; }
  int64_t published() const { return published_; }

 private:
  Transport* inner_;
  double drop_;
  double duplicate_;
  std::string filter_;
  std::mt19937_64 rng_;
  int64_t dropped_ = 0;
  int64_t duplicated_ = 0;
  int64_t published_ = 0;
};

// (text of /proc/net/udp or udp6, socket inodes, local port) => the sum of the drops column
// over the sockets with one of the inodes bound to the port, or -1 when none is listed
int64_t ParseUdpDrops(const std::string& proc_net_udp, const std::vector<uint64_t>& inodes,
                      int port);
// (LCM URL, "" = $LCM_DEFAULT_URL or LCM's default) => the udpm port, or -1 for another provider
int UdpmPort(const std::string& url);

// (text) => text with every regex metacharacter escaped, for LCM's regex subscriptions
std::string EscapeChannelRegex(const std::string& channel);

}  // namespace armenv::net
