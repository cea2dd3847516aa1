// What the net tests over memq:// share (net_server_test.cc, net_trust_util.h): draining the
// transport's queue and capturing the raw messages of one channel.
#pragma once

#include <gtest/gtest.h>
#include <armenv_msgs/batch_reply_t.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "env/net/transport.h"
#include "env/net/wire.h"

namespace armenv::net::testing {

// drains every queued message (handlers may queue more: loop until idle)
inline void Pump(Transport* t) {
  for (int k = 0; k < 100000 && t->Handle(0) > 0; ++k) {
  }
}

// captures the raw messages on one channel
struct Capture {
  Capture(Transport* t, const std::string& channel) {
    t->Subscribe(channel, [this](const std::string&, const uint8_t* d, int n) {
      messages.emplace_back(d, d + n);
    });
  }
  std::vector<std::vector<uint8_t>> messages;
  // the last message as a batch reply, without its last `trailer` bytes
  armenv_msgs::batch_reply_t LastBatch(int trailer = 0) const {
    armenv_msgs::batch_reply_t m;
    EXPECT_FALSE(messages.empty());
    if (messages.empty()) return m;
    const auto& b = messages.back();
    EXPECT_EQ(SafeDecode(BatchReplySchema(), b.data(), b.size() - trailer, &m), WireError::kNone);
    return m;
  }
};

}  // namespace armenv::net::testing
