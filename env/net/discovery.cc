#include "env/net/discovery.h"

#include <armenv_msgs/announce_t.hpp>

#include <chrono>

#include "env/net/protocol.h"
#include "env/net/wire.h"

namespace armenv::net {

namespace {
constexpr int kHandleSliceMs = 50;  // one Handle call at most, so the wait ends on time
}  // namespace

std::string DiscoverServer(Transport* transport, int wait_ms, const AuthKey& auth,
                           const std::string& wanted) {
  std::string found;
  const int token =
      transport->Subscribe(kAnnounceChannel, [&](const std::string&, const uint8_t* d, int n) {
        armenv_msgs::announce_t a;
        if (found.empty() && auth.Verify(d, n) &&
            SafeDecode(AnnounceSchema(), d, auth.PayloadSize(n), &a) == WireError::kNone &&
            ValidServerName(a.server_name) && (wanted.empty() || a.server_name == wanted)) {
          found = a.server_name;
        }
      });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(wait_ms);
  while (found.empty() && std::chrono::steady_clock::now() < deadline) {
    transport->Handle(kHandleSliceMs);
  }
  transport->Unsubscribe(token);
  return found;
}

}  // namespace armenv::net
