#include "env/net/discovery.h"

#include <armenv_msgs/announce_t.hpp>

#include <chrono>

#include "env/net/protocol.h"
#include "env/net/wire.h"

namespace armenv::net {

namespace {
constexpr int kHandleSliceMs = 50;  // one Handle call at most, so the wait ends on time
}  // namespace

bool DecodeAnnounce(const AuthKey& auth, const uint8_t* data, int size,
                    armenv_msgs::announce_t* a) {
  if (SafeDecode(AnnounceSchema(), data, auth.PayloadSize(size), a) == WireError::kNone) {
    return true;
  }
  // without a key, a keyed server's heartbeat (its 32-byte trailer) still names a server: the
  // requests to it then time out saying that it may require a key
  return !auth.enabled() && size > kAuthTagBytes &&
         SafeDecode(AnnounceSchema(), data, size - kAuthTagBytes, a) == WireError::kNone;
}

std::string DiscoverServer(Transport* transport, int wait_ms, const AuthKey& auth,
                           const std::string& wanted) {
  std::string found;
  const int token =
      transport->Subscribe(kAnnounceChannel, [&](const std::string&, const uint8_t* d, int n) {
        armenv_msgs::announce_t a;
        if (found.empty() && auth.Verify(d, n) && DecodeAnnounce(auth, d, n, &a) &&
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
