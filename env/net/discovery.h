// Finding servers: every armenv server publishes a heartbeat (announce_t) on the shared channel
// kAnnounceChannel about once a second (ServerOptions::announce_period); a client that does not
// know a server's name, or waits for one that is still starting, listens there.
#pragma once

#include <armenv_msgs/announce_t.hpp>

#include <cstdint>
#include <string>

#include "env/net/auth.h"
#include "env/net/transport.h"

namespace armenv::net {

// (key, raw heartbeat bytes, already verified with the key) => true and *a decoded when the
// bytes are a well-formed announce_t (wire validation): after its trailer with a key, and
// without a key also one carrying a trailer (a keyed server's: it is a server all the same, and
// a client then learns from its timeout that it may require a key)
bool DecodeAnnounce(const AuthKey& auth, const uint8_t* data, int size, armenv_msgs::announce_t* a);

// (transport, wait (ms, >= 0), key, wanted name or "") => the name of the first server heard on
// kAnnounceChannel within the wait: a well-formed heartbeat (DecodeAnnounce) with a valid server
// name, signed with the key when there is one, and named `wanted` when that is given; "" when
// none was heard. Handles the transport's messages meanwhile (every subscriber's, as Handle
// does) and leaves no subscription behind.
std::string DiscoverServer(Transport* transport, int wait_ms, const AuthKey& auth,
                           const std::string& wanted = "");

}  // namespace armenv::net
