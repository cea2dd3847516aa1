#include "env/net/transport.h"

#include <lcm/lcm.h>

#include <stdexcept>

namespace armenv::net {
namespace {

// the C trampoline: user data is the Subscription's handler
void DispatchRaw(const lcm_recv_buf_t* rbuf, const char* channel, void* user) {
  auto* handler = static_cast<Transport::Handler*>(user);
  (*handler)(channel, static_cast<const uint8_t*>(rbuf->data), static_cast<int>(rbuf->data_size));
}

}  // namespace

std::string EscapeChannelRegex(const std::string& channel) {
  std::string out;
  for (char c : channel) {
    if (std::string("\\^$.|?*+()[]{}").find(c) != std::string::npos) out += '\\';
    out += c;
  }
  return out;
}

LcmTransport::LcmTransport(const std::string& url) : url_(url) {
  lcm_ = lcm_create(url.empty() ? nullptr : url.c_str());
  if (lcm_ == nullptr) {
    throw std::runtime_error("cannot start LCM on '" + (url.empty() ? "LCM_DEFAULT_URL" : url) +
                             "'");
  }
}

LcmTransport::~LcmTransport() {
  for (auto& [token, sub] : subs_) lcm_unsubscribe(lcm_, sub->lcm_sub);
  subs_.clear();
  lcm_destroy(lcm_);
}

int LcmTransport::Publish(const std::string& channel, const uint8_t* data, int size) {
  return lcm_publish(lcm_, channel.c_str(), data, static_cast<unsigned int>(size));
}

int LcmTransport::Subscribe(const std::string& channel, Handler handler) {
  auto sub = std::make_unique<Subscription>();
  sub->handler = std::move(handler);
  sub->lcm_sub =
      lcm_subscribe(lcm_, EscapeChannelRegex(channel).c_str(), &DispatchRaw, &sub->handler);
  if (sub->lcm_sub == nullptr) throw std::runtime_error("cannot subscribe to '" + channel + "'");
  // keep every queued message: a burst of requests must not be dropped by LCM before we
  // count it (the kernel's socket buffer still bounds udpm)
  lcm_subscription_set_queue_capacity(sub->lcm_sub, 100000);
  const int token = next_token_++;
  subs_[token] = std::move(sub);
  return token;
}

void LcmTransport::Unsubscribe(int token) {
  auto it = subs_.find(token);
  if (it == subs_.end()) return;
  lcm_unsubscribe(lcm_, it->second->lcm_sub);
  subs_.erase(it);
}

int LcmTransport::Handle(int timeout_ms) { return lcm_handle_timeout(lcm_, timeout_ms); }

FaultyTransport::FaultyTransport(Transport* inner, double drop, double duplicate, uint64_t seed,
                                 std::string filter)
    : inner_(inner), drop_(drop), duplicate_(duplicate), filter_(std::move(filter)), rng_(seed) {}

int FaultyTransport::Publish(const std::string& channel, const uint8_t* data, int size) {
  ++published_;
  if (!filter_.empty() && channel.find(filter_) == std::string::npos) {
    return inner_->Publish(channel, data, size);
  }
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (u(rng_) < drop_) {
    ++dropped_;
    return 0;
  }
  int rc = inner_->Publish(channel, data, size);
  if (u(rng_) < duplicate_) {
    ++duplicated_;
    inner_->Publish(channel, data, size);
  }
  return rc;
}

}  // namespace armenv::net
